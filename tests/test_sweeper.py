"""touchlab's sweeper composes only a sweep's first job before launching; the CLI checks every value first."""
from __future__ import annotations

import pytest
from hydra._internal.config_loader_impl import ConfigLoaderImpl

from touchlab.cli import main
from touchlab.config import compose
from touchlab.jobs import follow, train

SWEEP = ["follow", "-m", "r_init_mm=-2,0,2", "perception=oracle", "tracking.enabled=false", "hydra.launcher.n_jobs=1"]


def test_every_job_uses_the_touchlab_sweeper_unless_told_otherwise():
    assert compose("follow").hydra.sweeper._target_.endswith("touchlab_sweeper.TouchlabSweeper")
    assert compose("train", ["hydra/sweeper=basic"]).hydra.sweeper._target_.endswith("basic_sweeper.BasicSweeper")


@pytest.mark.parametrize(("sweeper", "composed_r"), [("touchlab", ["-2", "-2", "0", "2"]),
                                                    ("basic", ["-2", "0", "2", "-2", "0", "2"])])
def test_the_launching_process_composes_only_the_first_job(sweeper, composed_r, outputs, monkeypatch):
    """Three jobs in one process: Hydra's check composes 1 (touchlab) or 3 (basic) configs, each job its own."""
    composed, ran = [], []
    original = ConfigLoaderImpl.load_sweep_config
    monkeypatch.setattr(ConfigLoaderImpl, "load_sweep_config",
                        lambda self, master_config, sweep_overrides: composed.append(list(sweep_overrides))
                        or original(self, master_config, sweep_overrides))
    monkeypatch.setattr(follow, "run", lambda cfg: ran.append(float(cfg.r_init_mm)))
    assert main([*SWEEP, f"hydra/sweeper={sweeper}"]) == 0
    assert ran == [-2.0, 0.0, 2.0]
    assert [overrides[0].removeprefix("r_init_mm=") for overrides in composed] == composed_r


def test_a_bad_later_option_of_a_sweep_stops_it_before_any_job(outputs, monkeypatch, capsys):
    ran = []
    monkeypatch.setattr(follow, "run", lambda cfg: ran.append(cfg))
    assert main(["follow", "-m", "object=disk,nope", "perception=oracle"]) == 2
    assert "object='nope' is not an available option; valid options for 'object':" in capsys.readouterr().err
    assert ran == [] and not (outputs / "mlflow.db").exists()  # no job, no parent run


def test_every_option_of_a_swept_group_is_checked_before_any_job(outputs, monkeypatch, capsys):
    """model.dropout is a key of cnn_a, not of pin_bayes: the sweep's second job would fail; none starts."""
    ran = []
    monkeypatch.setattr(train, "run", lambda cfg: ran.append(cfg))
    assert main(["train", "-m", "model=cnn_a,pin_bayes", "model.dropout=0.1", "hydra.launcher.n_jobs=1"]) == 2
    err = capsys.readouterr().err
    assert "model.dropout: not a key of the train config" in err and "(in the sweep's job with model=pin_bayes)" in err
    assert ran == [] and not (outputs / "mlflow.db").exists()  # no job, no parent run


def test_every_value_of_a_sweep_is_checked_against_the_other_keys_of_its_job(outputs, monkeypatch, capsys):
    """r_init_mm must lie within ±max_offset_mm of the same job: 12 is fine with 15, not with 10."""
    ran = []
    monkeypatch.setattr(follow, "run", lambda cfg: ran.append(cfg))
    assert main(["follow", "-m", "r_init_mm=0,12", "max_offset_mm=15,10", "perception=oracle"]) == 2
    assert "r_init_mm=12.0: must be a number in (-10, 10)" in capsys.readouterr().err
    assert ran == []
