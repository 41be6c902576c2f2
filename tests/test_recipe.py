"""Training recipes (conf/recipe): what a chosen recipe puts in the train config, what a reproduce preset's
train steps get, and that the paper's recipe trains on the paper's learning-rate schedule."""
import pytest
import torch
from omegaconf import OmegaConf

from touchlab.config import CONF_DIR, compose
from touchlab.jobs.train import model_config
from touchlab.plugins import build_kind
from touchlab.task import task_of
from touchlab.training import EdgePoseRegressor

RECIPES = sorted(p.stem for p in (CONF_DIR / "recipe").glob("*.yaml"))
PRESETS = sorted(p.stem for p in (CONF_DIR / "preset").glob("*.yaml")
                 if "train" in OmegaConf.load(p))  # a follow-only preset (preset=surface) trains nothing


def recipe_file(name: str) -> dict:
    """The keys and values ``conf/recipe/NAME.yaml`` sets."""
    return OmegaConf.to_container(OmegaConf.load(CONF_DIR / "recipe" / f"{name}.yaml"))


def recipe_of(cfg, keys) -> dict:
    return {key: cfg[key] for key in keys}


def preset_train(preset: str):
    """The train config a reproduce step gets from ``preset``: its ``train`` settings as overrides, as
    ``touchlab.jobs.reproduce.run`` passes them."""
    settings = compose("reproduce", [f"preset={preset}"]).preset.train
    return compose("train", [f"{key}={value}" for key, value in settings.items()])


def test_each_recipe_sets_its_keys_on_the_train_config_and_the_default_is_fast():
    files = {name: recipe_file(name) for name in RECIPES}
    assert len({str(keys) for keys in files.values()}) == len(files) >= 2  # choosing one changes the config
    for name, keys in files.items():
        assert recipe_of(compose("train", [f"recipe={name}"]), keys) == keys, name
    assert recipe_of(compose("train"), files["fast"]) == files["fast"]


def test_a_key_given_with_a_recipe_overrides_only_that_key():
    keys = recipe_file("paper_2019")
    epochs = keys["max_epochs"] + 3
    assert recipe_of(compose("train", ["recipe=paper_2019", f"max_epochs={epochs}"]), keys) == keys | {"max_epochs": epochs}


@pytest.mark.parametrize("preset", PRESETS)
def test_a_presets_train_steps_get_its_recipe_with_its_own_settings_on_top(preset):
    settings = OmegaConf.to_container(compose("reproduce", [f"preset={preset}"]).preset.train)
    keys = recipe_file(settings.pop("recipe"))
    assert set(settings) <= set(keys)  # a preset adjusts recipe keys only
    assert recipe_of(preset_train(preset), keys) == keys | settings


def test_the_paper_presets_differ_only_in_their_training_recipe_and_paper_is_the_default():
    paper, paper_2019 = (OmegaConf.to_container(compose("reproduce", [f"preset={name}"]).preset)
                         for name in ("paper", "paper_2019"))
    assert paper.pop("train") != paper_2019.pop("train")
    assert {k: v for k, v in paper.items() if k != "name"} == {k: v for k, v in paper_2019.items() if k != "name"}
    assert OmegaConf.to_container(compose("reproduce").preset) == OmegaConf.to_container(
        compose("reproduce", ["preset=paper"]).preset)


def test_the_paper_recipe_trains_on_the_papers_schedule():
    """§III-B: Adam at 1e-4, Keras decay 1e-6 stepped every batch (lr / (1 + 1e-6·steps)), batches of 32,
    early stopping with patience 5, at most 30 epochs: here as the optimiser the recipe's module builds."""
    cfg = compose("train", ["recipe=paper_2019"])
    assert (cfg.batch_size, cfg.patience, cfg.max_epochs) == (32, 5, 30)
    regressor = EdgePoseRegressor(build_kind("model", model_config(cfg, task_of(cfg.task), 1)), lr=cfg.lr, decay=cfg.decay,
                                  lr_schedule=cfg.lr_schedule)
    optimisers = regressor.configure_optimizers()
    optimiser, schedule = optimisers["optimizer"], optimisers["lr_scheduler"]["scheduler"]
    assert isinstance(optimiser, torch.optim.Adam) and optimisers["lr_scheduler"]["interval"] == "step"
    for _ in range(1000):
        optimiser.step()
        schedule.step()
    assert optimiser.param_groups[0]["lr"] == pytest.approx(1e-4 / (1 + 1e-6 * 1000), rel=1e-9)
