"""``touchlab correct``: a model's readings corrected for a new sensor by a polynomial fitted on labelled taps.

The fit must recover a known map, cross-validation must tell a quadratic bias from a linear one, the
correction must travel in the model file (and be dropped when the network trains on), and the job must
write a corrected model that reads the labelled sensor better, tracked in MLflow."""
from __future__ import annotations

import copy

import mlflow
import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from test_adapt import BN_CONFIG
from test_follow import job_config
from test_gaussian_head import SIZE, blob_frames
from touchlab.dataset import DatasetWriter
from touchlab.errors import TouchlabError
from touchlab.jobs import correct
from touchlab.model.reading_correction import (ReadingCorrection, cross_validated, fit_correction, monomials,
                                               normalised_error)
from touchlab.model.store import load_model, save_like, save_model
from touchlab.plugins import build_kind


def _quadratic_bias(readings: np.ndarray) -> np.ndarray:
    """How a sensor's truth relates to a model's readings here: a depth read short and a tilt that leaks into the other."""
    z, rx, ry = readings.T
    return np.column_stack([1.3 * z + 0.1 * z ** 2 - 0.4, 0.7 * rx + 0.2 * ry + 0.01 * rx * ry, 0.8 * ry - 0.02 * rx ** 2])


def test_the_terms_are_every_monomial_up_to_the_degree():
    terms = monomials(3, 2)
    assert terms.shape == (10, 3) and terms[0].tolist() == [0, 0, 0]
    assert sorted(map(tuple, terms.tolist())) == sorted({tuple(e) for e in terms.tolist()})  # no repeat
    assert terms.sum(axis=1).max() == 2 and len(monomials(3, 3)) == 20 and len(monomials(2, 1)) == 3


def test_the_fit_recovers_a_known_map_and_cross_validation_finds_its_degree():
    rng = np.random.default_rng(0)
    readings = np.column_stack([rng.uniform(1, 5, 200), rng.uniform(-20, 20, 200), rng.uniform(-20, 20, 200)])
    noise = rng.normal(0, [0.02, 0.2, 0.2], readings.shape)
    truth = _quadratic_bias(readings) + noise
    held_out = cross_validated(readings, truth, [1, 2, 3])
    assert held_out[2] < 0.5 * held_out[1], held_out  # a quadratic bias needs the quadratic terms
    assert abs(held_out[3] - held_out[2]) < 0.1 * held_out[2]  # and gains nothing from cubic ones
    correction = fit_correction(readings, truth, 2)
    fresh = np.column_stack([rng.uniform(1, 5, 500), rng.uniform(-20, 20, 500), rng.uniform(-20, 20, 500)])
    error = np.abs(correction(fresh) - _quadratic_bias(fresh)).mean(axis=0)
    assert np.all(error < [0.01, 0.1, 0.1]), error  # within the labels' noise, on readings it never saw
    assert correction.degree == 2
    spread = truth.std(axis=0)
    assert normalised_error(correction(readings), truth, spread) < 0.1 * normalised_error(readings, truth, spread)


def test_too_few_labelled_taps_for_the_terms_are_refused():
    with pytest.raises(TouchlabError, match="20 terms, more than the 12 labelled readings"):
        fit_correction(np.zeros((12, 3)), np.zeros((12, 3)), 3)
    assert list(cross_validated(np.random.default_rng(0).normal(size=(12, 3)), np.zeros((12, 3)), [1, 2, 3])) == [1]
    with pytest.raises(TouchlabError, match="folds=1"):
        cross_validated(np.zeros((12, 3)), np.zeros((12, 3)), [1], folds=1)


def _model() -> torch.nn.Module:
    torch.manual_seed(0)
    model = build_kind("model", OmegaConf.create(BN_CONFIG))
    model.set_target_normalisation([3.0, 0.0, 0.0], [1.5, 15.0, 15.0])
    return model.eval()


def test_a_correction_travels_in_the_model_file_and_training_on_drops_it(tmp_path):
    model, config = _model(), OmegaConf.create(BN_CONFIG)
    source = save_model(model, config, tmp_path / "source.pt")
    images = blob_frames(64, 0)[0].images.numpy()
    raw = model.predict(images)
    correction = fit_correction(raw, _quadratic_bias(raw), 2)
    model.correct_readings(correction)
    np.testing.assert_allclose(model.predict(images), correction(raw))
    path = save_like(model, source, tmp_path / "corrected.pt")
    loaded = load_model(path)
    np.testing.assert_allclose(loaded.predict(images), correction(raw), rtol=1e-12)
    assert loaded.reading_correction.degree == 2
    assert load_model(source).reading_correction is None
    trained_on = _model()
    trained_on.start_from(loaded)  # a network trained further reads differently: it starts uncorrected
    assert trained_on.reading_correction is None
    np.testing.assert_allclose(trained_on.predict(images), raw, rtol=1e-6)
    loaded.correct_readings(None)
    np.testing.assert_allclose(loaded.predict(images), raw, rtol=1e-6)
    assert not any(k.startswith("correction_") for k in loaded.state_dict())


def test_a_wrapping_angle_or_another_task_width_is_refused():
    task = copy.deepcopy(OmegaConf.to_container(OmegaConf.create(BN_CONFIG["task"])))
    task["targets"][2]["wrap"] = True
    wrapping = build_kind("model", OmegaConf.create({**BN_CONFIG, "task": task}))
    two = ReadingCorrection(np.zeros(2), np.ones(2), monomials(2, 1), np.zeros((3, 2)))
    with pytest.raises(TouchlabError, match="wrapping angle Ry"):
        wrapping.correct_readings(fit_correction(np.random.default_rng(0).normal(size=(20, 3)), np.zeros((20, 3)), 1))
    with pytest.raises(TouchlabError, match="maps 2 targets, the model reads 3"):
        _model().correct_readings(two)


@pytest.mark.integration
def test_the_correct_job_writes_a_model_that_reads_the_labelled_sensor_better(tmp_path, outputs, monkeypatch):
    monkeypatch.chdir(tmp_path)
    model, config = _model(), OmegaConf.create(BN_CONFIG)
    source = save_model(model, config, tmp_path / "source.pt")
    frames = np.repeat(blob_frames(40, 4)[0].images.numpy()[:, None], 2, axis=1)  # 40 taps of 2 (equal) frames
    readings = model.predict(frames[:, 0])
    truth = _quadratic_bias(readings)  # the sensor's labels: the model's first-frame reading, biased
    data = tmp_path / "labelled.h5"
    columns = {"pose_z": np.float64, "pose_Rx": np.float64, "pose_Ry": np.float64}
    with DatasetWriter(data, (SIZE, SIZE), 2, planned_taps=40, label_columns=columns) as writer:
        for tap, label in zip(frames, truth):
            writer.write_tap(tap, dict(zip(columns, label)))
    store = tmp_path / "mlflow.db"
    with pytest.raises(TouchlabError, match="taps=41: .* holds 40 taps"):
        correct.run(job_config("correct", [f"model_path={source}", f"path={data}", "taps=41"]))
    path = correct.run(job_config("correct", [f"model_path={source}", f"path={data}", "degrees=[1,2]",
                                              f"tracking.uri=sqlite:///{store}"]))
    corrected = load_model(path)
    before = np.abs(readings - truth).mean(axis=0)
    after = np.abs(corrected.predict(frames[:, 0]) - truth).mean(axis=0)
    assert np.all(after < 0.2 * before), (before, after)
    for key, value in load_model(source).state_dict().items():
        torch.testing.assert_close(corrected.state_dict()[key], value, rtol=0, atol=0)  # no weight changed
    mlflow.set_tracking_uri(f"sqlite:///{store}")
    (run,) = mlflow.search_runs(experiment_names=["correct"], output_format="list")
    assert run.data.metrics["taps"] == 40 and run.data.metrics["frames"] == 80 and run.data.metrics["degree"] == 2
    assert run.data.metrics["labelled_mae_z_mm_after"] < run.data.metrics["labelled_mae_z_mm_before"]
    with pytest.raises(TouchlabError, match="already keeps a reading correction"):
        correct.run(job_config("correct", [f"model_path={path}", f"path={data}"]))
