"""``touchlab transfer`` end to end on generated data: a "real" sensor (another sim's constants) and the sim.

The real taps here are a simulated sensor with other constants than the one the sim models train on,
so the benchmark's own machinery (labelled subset, reference, sim collections, fine-tuning, scoring,
gaps, MLflow parent and children) runs as it does on the public data, in seconds.
"""
from __future__ import annotations

import csv
import json
import math

import mlflow
import numpy as np
import pytest
from hydra import initialize_config_dir
from omegaconf import open_dict

from touchlab.config import CONF_DIR, compose
from touchlab.dataset import open_dataset
from touchlab import reading_calibration
from touchlab.errors import TouchlabError
from touchlab.jobs import collect, transfer
from touchlab.jobs.steps import Steps

SMALL = ["object=flat", "tracking.enabled=false", "sensor.image_size=[32,32]", "task.ranges.pose_z=[1.0,4.0]",
         "task.ranges.pose_Rx=[-15,15]", "task.ranges.pose_Ry=[-15,15]", "preprocess={threshold:[7,-3],size:[32,32]}"]
TRAIN = ('["model.image_size=[32,32]","model.batch_norm=true","max_epochs=2","batch_size=8","lr=2e-3","threads=1",'
         '"val_fraction=0.2"]')


def _collect(path, taps: int, seed: int, *extra: str) -> None:
    cfg = compose("collect", ["task=surface_3d", *SMALL, "preview_taps=1", f"taps={taps}", f"path={path}",
                              f"seed={seed}", *extra])
    with open_dict(cfg):
        del cfg["hydra"]
    collect.run(cfg)


@pytest.mark.slow  # about 80 s of CPU: four trainings and four evaluations
@pytest.mark.integration
def test_the_benchmark_scores_every_row_against_the_real_trained_reference(outputs, monkeypatch):
    monkeypatch.chdir(outputs.parent)
    real = outputs / "real"
    _collect(real / "train.h5", 40, 1, "sensor.pin_rings=4", "sensor.membrane_sigma_mm=3.0")
    _collect(real / "test.h5", 16, 2, "sensor.pin_rings=4", "sensor.membrane_sigma_mm=3.0")
    store = outputs / "mlflow.db"
    cfg = compose("transfer", [f"workdir={outputs / 'transfer'}", f"real_train={real / 'train.h5'}",
                               f"real_test={real / 'test.h5'}", "labelled_taps=12", "sim_taps=24",
                               f"tracking.uri=sqlite:///{store}",
                               f"sim={json.dumps(SMALL[:1] + SMALL[2:])}", 'sensors=[{name:coarse,overrides:["sensor.pin_rings=3"]}]',
                               f"train={TRAIN}", "sim_train=[]", 'finetune_train=["max_epochs=1"]',
                               "levers=[calibration,randomisation,translation,adapt,correction,finetune]",
                               "randomisation={dot_radius_mm:[0.4,0.9],blur_px:[0.5,1.0]}",
                               'calibrate=["max_evaluations=4","task.shear=null","fit=[dot_radius_mm]","compare.radius_px=14",'
                               '"compare.grid_step_px=4","compare.blur_px=1","compare.rest_taps=3","shown_taps=1"]',
                               'translate=["epochs=2","batch_size=4","translator.base_channels=4","translator.depth=2"]'])
    with open_dict(cfg):
        del cfg["hydra"]
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):  # as inside `touchlab transfer`
        results = transfer.run(cfg)
    labels = ["real, all taps (reference)", "real, 12 taps", "sim coarse", "sim coarse + calibration",
              "sim coarse + randomisation", "sim coarse + translation", "sim coarse + batch statistics of the real images",
              "sim coarse + reading correction from 12 real taps",
              "sim coarse + batch statistics of the real images + reading correction from 12 real taps",
              "sim coarse + fine-tune on 12 real taps",
              "sim coarse + calibration + randomisation + translation",
              "sim coarse + calibration + randomisation + translation + fine-tune on 12 real taps"]
    assert list(results) == labels
    workdir = outputs / "transfer"
    with open(workdir / "transfer.csv") as fh:
        rows = {row["model"]: row for row in csv.DictReader(fh)}
    assert list(rows) == labels
    for key in ("z_mm", "Rx_deg", "Ry_deg"):
        assert float(rows[labels[0]][f"gap_{key}"]) == pytest.approx(1.0)
        for label in labels:
            mae = results[label][f"mae_{key}"]
            assert math.isfinite(mae) and mae > 0
            assert float(rows[label][f"gap_{key}"]) == pytest.approx(mae / results[labels[0]][f"mae_{key}"])
    with open_dataset(workdir / "datasets" / "real_labelled_12.h5") as labelled, \
            open_dataset(real / "train.h5") as train:
        train_labels = {"pose_Rx": train.column("pose_Rx")}
        assert len(labelled) == 12
        np.testing.assert_array_equal(labelled.images[11], train.images[11])
    with open_dataset(workdir / "datasets" / "coarse.h5") as sim:
        assert len(sim) == 24 and "pin_rings: 3" in sim.attrs["sensor"]
    with open_dataset(workdir / "datasets" / "coarse-randomised.h5") as randomised:
        drawn = randomised.labels["rand_dot_radius_mm"]
        assert len(randomised) == 24 and drawn.min() >= 0.4 and drawn.max() <= 0.9 and np.ptp(drawn) > 0.2
    assert (workdir / "transfer_gap.png").stat().st_size > 0
    client = mlflow.MlflowClient(f"sqlite:///{store}")
    experiment = client.get_experiment_by_name("transfer")
    runs = client.search_runs([experiment.experiment_id])
    parents = [r for r in runs if r.info.run_name == "transfer-surface_3d"]
    assert len(parents) == 1
    children = [r for r in runs if r.data.tags.get("mlflow.parentRunId") == parents[0].info.run_id]
    evaluated = {r.info.run_name: r.data.metrics for r in children if r.info.run_name.startswith("transfer-")}
    assert len(evaluated) == len(labels)
    fitted = json.loads((workdir / "steps" / "calibrate-real-coarse" / "fitted.json").read_text())
    with open_dataset(workdir / "datasets" / "coarse-calibrated.h5") as calibrated:  # collected with the fit
        assert f"dot_radius_mm: {fitted['sensor']['dot_radius_mm']:.6g}" in calibrated.attrs["sensor"]
    with open_dataset(workdir / "datasets" / "coarse-paired.h5") as paired:  # at the labelled taps' poses
        np.testing.assert_allclose(paired.column("pose_Rx"), train_labels["pose_Rx"][:12], atol=1e-9)
    assert evaluated["transfer-sim-coarse-translation"]["mae_z_mm"] != evaluated["transfer-sim-coarse"]["mae_z_mm"]
    with open_dataset(workdir / "datasets" / "coarse-all.h5") as every:  # randomised in what was not fitted
        assert "rand_blur_px" in every.labels and "rand_dot_radius_mm" not in every.labels
    assert evaluated["transfer-sim-coarse"]["mae_Rx_deg"] == pytest.approx(results["sim coarse"]["mae_Rx_deg"])
    assert parents[0].data.metrics["gap_sim_coarse_Rx_deg"] == pytest.approx(float(rows["sim coarse"]["gap_Rx_deg"]))


def test_a_missing_real_dataset_or_an_unknown_lever_is_one_clear_error(tmp_path):
    cfg = compose("transfer", [f"real_train={tmp_path / 'none.h5'}"])
    with pytest.raises(Exception, match="real_train=.*does not exist; import the real data first"):
        transfer._check_inputs(cfg)
    (tmp_path / "a.h5").write_bytes(b"")
    cfg = compose("transfer", [f"real_train={tmp_path / 'a.h5'}", f"real_test={tmp_path / 'a.h5'}",
                               "levers=[finetune,warp]"])
    with pytest.raises(Exception, match="warp is not a lever; use calibration, randomisation, translation, reading, adapt, correction, finetune"):
        transfer._check_inputs(cfg)


def test_the_adapt_lever_is_refused_up_front_for_models_without_batch_norm(tmp_path):
    cfg = compose("transfer", [f"workdir={tmp_path}", "levers=[adapt]", 'train=["model=cnn_a"]'])
    default = compose("transfer", [f"workdir={tmp_path}", "levers=[adapt]"])
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):  # as inside `touchlab transfer`
        with pytest.raises(TouchlabError, match="adapt lever re-estimates batch-norm statistics.*batch_norm=false"):
            transfer._check_adaptable(cfg, Steps(cfg, total=1, job="transfer"))
        transfer._check_adaptable(default, Steps(default, total=1, job="transfer"))  # cnn_real has batch norm


@pytest.mark.slow  # about 60 s of CPU: four trainings, two readings, three evaluations
@pytest.mark.integration
def test_the_reading_lever_collects_again_with_the_constants_its_reading_gave(outputs, monkeypatch):
    monkeypatch.chdir(outputs.parent)
    real = outputs / "real"
    # the "real" rig: a sim whose camera is turned and whose depth zero lies above the first touch
    rig = ["sensor.pin_rings=4", "sensor.image_rotation_deg=20", "sensor.depth_offset_mm=0.5"]
    _collect(real / "train.h5", 40, 1, *rig)
    _collect(real / "test.h5", 16, 2, *rig)
    cfg = compose("transfer", [f"workdir={outputs / 'transfer'}", f"real_train={real / 'train.h5'}",
                               f"real_test={real / 'test.h5'}", "labelled_taps=20", "sim_taps=40",
                               "tracking.enabled=false", f"sim={json.dumps(SMALL[:1] + SMALL[2:])}",
                               'sensors=[{name:coarse,overrides:["sensor.pin_rings=4","sensor.image_rotation_deg=5"]}]',
                               f"train={TRAIN}",
                               "sim_train=[]", 'finetune_train=["max_epochs=1"]', "levers=[reading,finetune]",
                               "reading_rounds=1"])
    with open_dict(cfg):
        del cfg["hydra"]
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        results = transfer.run(cfg)
    assert list(results) == ["real, all taps (reference)", "real, 20 taps", "sim coarse",
                             "sim coarse + reading calibration",
                             "sim coarse + reading calibration + fine-tune on 20 real taps",
                             "sim coarse + fine-tune on 20 real taps"]
    workdir = outputs / "transfer"
    record = json.loads((workdir / transfer.READING_FILE).read_text())
    assert len(record["rounds"]) == 1
    first = record["rounds"][0]
    # round 0 is the base sensor itself, kept unless the round reads the labelled taps better
    assert record["chosen_round"] == (1 if first["score"] < 1.0 else 0)
    chosen = first if record["chosen_round"] == 1 else {"dataset": str(workdir / "datasets" / "coarse.h5"),
                                                        "constants": {"image_rotation_deg": 5.0, "depth_offset_mm": 0.0}}
    assert first["reading"] == record["base_reading"] and first["reading"]["taps"] == 20
    reading = reading_calibration.Reading(**first["reading"])
    start = {"image_rotation_deg": 5.0, "depth_offset_mm": 0.0}  # the base sensor's own
    assert (first["constants"], first["notes"]) == reading_calibration.updated(start, reading)
    own = reading_calibration.Reading(**first["model_reading"])
    assert first["score"] == pytest.approx(own.score(reading))
    assert all(math.isfinite(value) for value in own.mae.values())
    with open_dataset(chosen["dataset"]) as again:  # collected with what the reading gave
        for key, value in chosen["constants"].items():
            assert f"{key}: {value:.4g}" in again.attrs["sensor"]
