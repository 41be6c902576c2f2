"""Training recipes (conf/recipe): the fast default, the paper's exact one, and the presets choosing them."""
import pytest

from touchlab.config import compose

RECIPE_KEYS = ("max_epochs", "patience", "batch_size", "lr", "decay", "lr_schedule")
FAST = dict(max_epochs=6, patience=5, batch_size=32, lr=1.5e-3, decay=1e-6, lr_schedule="onecycle")
PAPER_2019 = dict(max_epochs=30, patience=5, batch_size=32, lr=1e-4, decay=1e-6, lr_schedule="keras_decay")


def recipe_of(cfg) -> dict:
    return {key: cfg[key] for key in RECIPE_KEYS}


def preset_train(preset: str, overrides: list[str] | None = None):
    """The train config a reproduce step gets from ``preset``: its ``train`` settings as overrides, as
    ``touchlab.jobs.reproduce.run`` passes them."""
    settings = compose("reproduce", [f"preset={preset}"]).preset.train
    return compose("train", [f"{key}={value}" for key, value in settings.items()] + list(overrides or []))


def test_train_defaults_to_the_fast_recipe_and_selects_the_papers():
    assert recipe_of(compose("train")) == pytest.approx(FAST)
    assert recipe_of(compose("train", ["recipe=paper_2019"])) == pytest.approx(PAPER_2019)


def test_a_key_given_with_a_recipe_overrides_only_that_key():
    cfg = compose("train", ["recipe=paper_2019", "max_epochs=8"])
    assert recipe_of(cfg) == pytest.approx(PAPER_2019 | {"max_epochs": 8})


def test_reproduce_trains_with_the_fast_recipe_by_default_and_preset_paper_2019_is_the_paper_exactly():
    default = compose("reproduce")
    assert default.preset.name == "paper"
    assert recipe_of(preset_train("paper")) == pytest.approx(FAST)
    assert recipe_of(preset_train("paper_2019")) == pytest.approx(PAPER_2019)
    paper, paper_2019 = default.preset, compose("reproduce", ["preset=paper_2019"]).preset
    same = ("train_taps", "test_taps", "models", "tap_model", "slide_model", "follow")
    assert {k: paper[k] for k in same} == {k: paper_2019[k] for k in same}
    assert (paper.train_taps, paper.test_taps, list(paper.models)) == (2000, 2000, ["cnn_a", "cnn_b", "pin_bayes"])


def test_quick_keeps_the_recipe_it_was_measured_with_and_beyond_trains_fast():
    assert recipe_of(preset_train("quick")) == pytest.approx(PAPER_2019 | {"max_epochs": 8, "lr": 1e-3})
    assert recipe_of(preset_train("beyond")) == pytest.approx(FAST)
