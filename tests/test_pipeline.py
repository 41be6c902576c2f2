"""End to end on CPU: collect → train → evaluate through the real CLI, Lightning and an MLflow store."""
import csv
import signal
import subprocess
import time
from pathlib import Path

import mlflow
import numpy as np
import pytest

from conftest import TOUCHLAB, cli_env
from touchlab.config import compose
from touchlab.dataset import open_dataset
from touchlab.jobs import collect as collect_job
from touchlab.jobs.collect import draw_target
from touchlab.model.store import load_model

pytestmark = pytest.mark.integration


def touchlab(outputs: Path, *args: str, timeout: int = 600) -> subprocess.CompletedProcess:
    proc = subprocess.run([TOUCHLAB, *args], capture_output=True, text=True, env=cli_env(outputs), timeout=timeout)
    assert proc.returncode == 0, f"touchlab {' '.join(args)} failed:\n{proc.stdout}\n{proc.stderr}"
    return proc


def runs(outputs: Path, experiment: str):
    mlflow.set_tracking_uri(f"sqlite:///{outputs}/mlflow.db")
    return mlflow.search_runs(experiment_names=[experiment], output_format="list")


def wait_for_taps(path: Path, taps: int, proc: subprocess.Popen, timeout: float = 300) -> int:
    """Poll a dataset being written by ``proc`` until it holds ``taps`` taps; returns the count seen."""
    deadline = time.time() + timeout
    written = 0
    while time.time() < deadline and proc.poll() is None and written < taps:
        try:
            with open_dataset(path) as data:
                written = len(data)
        except Exception:  # not created yet, or mid-write: try again
            written = 0
        time.sleep(0.05)
    return written


@pytest.mark.slow  # minutes: a real 25-epoch training (CI runs the slow tier; test_training has a tiny fit)
def test_collect_train_evaluate_beats_constant_predictor(outputs):
    touchlab(outputs, "collect", "taps=120", "dataset=train")
    touchlab(outputs, "collect", "taps=40", "dataset=test", "seed=1")
    train = touchlab(outputs, "train", "dataset=train", "recipe=paper_2019", "max_epochs=25", "patience=25",
                     "lr=2e-3", "batch_size=16")
    model_path = next(line.split("model: ")[1] for line in train.stdout.splitlines() if "model: " in line)
    touchlab(outputs, "evaluate", f"model_path={model_path}", "dataset=test")

    (evaluation,) = runs(outputs, "evaluate")
    assert evaluation.info.status == "FINISHED"
    metrics = evaluation.data.metrics
    with open_dataset(outputs / "datasets" / "train.h5") as data:
        train_mean = data.targets().mean(0)
    with open_dataset(outputs / "datasets" / "test.h5") as data:
        constant_mae = np.abs(data.targets() - train_mean).mean(0)
    assert metrics["mae_r_mm"] < 0.6 * constant_mae[0], (metrics, constant_mae)
    assert metrics["mae_theta_deg"] < 0.8 * constant_mae[1], (metrics, constant_mae)

    (training,) = runs(outputs, "train")
    assert training.data.params["model.name"] == "cnn_a"
    assert "val_loss" in training.data.metrics and training.data.metrics["epochs"] >= 2
    collections = runs(outputs, "collect")
    assert sorted(r.data.metrics["taps_total"] for r in collections) == [40, 120]
    assert all(r.data.params["sensor.name"] == "tactip_sim" for r in collections)
    artifacts = {a.path for a in mlflow.MlflowClient().list_artifacts(evaluation.info.run_id)}
    assert {"error_heatmaps.png", "error_vs_r.png", "predictions.csv", "config.yaml"} <= artifacts
    frames = int(metrics["frames"]) // 40
    assert all(f"central_bias_r_mm_frame{k}" in metrics for k in range(frames)) and frames == 7

    # the same model twice as an ensemble (a Hydra list): the mean of two equal members is that model
    out = touchlab(outputs, "evaluate", f"model_path=[{model_path},{model_path}]", "dataset=test", "label=ensemble")
    assert "mean of 2 models" in out.stdout
    (ensemble,) = [r for r in runs(outputs, "evaluate") if r.info.run_name == "ensemble"]
    got = ensemble.data.metrics
    assert got["ensemble_size"] == 2 and got["central_member_spread_r_mm"] == pytest.approx(0.0, abs=1e-6)
    for key in ("central_mae_r_mm", "central_mae_theta_deg", "member0_central_mae_r_mm", "member1_central_mae_r_mm"):
        assert got[key] == pytest.approx(metrics["central_mae_r_mm" if "member" in key else key], rel=1e-5), key


def test_killed_collection_resumes_with_no_tap_lost_or_duplicated(outputs):
    taps = 150
    args = [TOUCHLAB, "collect", f"taps={taps}", "dataset=killed", "tracking.enabled=false"]
    proc = subprocess.Popen(args, env=cli_env(outputs), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    path = outputs / "datasets" / "killed.h5"
    written = wait_for_taps(path, 15, proc)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert 15 <= written < taps, f"the collection was not killed mid-run (had {written} taps)"

    touchlab(outputs, "collect", f"taps={taps}", "dataset=killed", "tracking.enabled=false")
    cfg = compose("collect", [f"taps={taps}"])
    expected = np.array([draw_target(cfg, k).r * 1e3 for k in range(taps)])
    with open_dataset(path) as data:
        assert len(data) == taps
        np.testing.assert_allclose(data.labels["r_mm"], expected, rtol=0, atol=1e-9)
        assert data.images.shape[0] == taps


def test_collect_rejects_an_inverted_range(outputs):
    proc = subprocess.run([TOUCHLAB, "collect", "taps=3", "r_range_mm=[9,-6]", "tracking.enabled=false"],
                          capture_output=True, text=True, env=cli_env(outputs), timeout=120)
    assert proc.returncode == 2
    assert "r_range_mm=[9.0, -6.0]" in proc.stderr and "minimum must not exceed the maximum" in proc.stderr


def test_import_a_bristol_folder_then_train_on_it_without_code(outputs, tmp_path):
    from test_import import YAW, bristol_folder, labels_of

    folder = bristol_folder(tmp_path / "published", "processed_images", "xyz", size=(60, 50), n=6)
    task = ["task=edge_3d", "task.targets.2.wrap=true"]  # its yaw spans ±180°
    proc = touchlab(outputs, "import", f"folder={folder}", "dataset=published", *task)
    out = outputs / "datasets" / "published.h5"
    assert "[touchlab import] 6 taps from" in proc.stdout
    assert "label columns: pose_x, pose_y, pose_z, pose_Rx, pose_Ry, pose_Rz, shear_x, shear_Rz, object_x, object" in proc.stdout
    assert f"-> {out} (train on it with dataset=published); MLflow run " in proc.stdout
    with open_dataset(out) as data:
        assert len(data) == 6 and data.image_shape == (128, 128)
        np.testing.assert_allclose(data.labels["pose_Rz"], YAW)
        np.testing.assert_allclose(data.labels["shear_x"], [labels_of(k)["shear_x"] for k in range(6)])
    (run,) = runs(outputs, "import")
    assert run.info.status == "FINISHED" and run.data.metrics["taps_total"] == 6
    assert run.data.tags["touchlab.dataset"] == str(out)
    proc = touchlab(outputs, "train", "dataset=published", *task, "model.conv_channels=[8,16]",
                    "max_epochs=1", "tracking.enabled=false")
    model_path = Path(proc.stdout.split("model: ")[-1].split()[0])
    model = load_model(model_path)
    assert [t.name for t in model.task.targets] == ["r", "z", "theta"]
    with open_dataset(out) as data:
        assert model.predict(data.load_images()[:, 0]).shape == (6, 3)


def test_a_terminated_job_is_marked_killed_not_left_running(outputs):
    args = [TOUCHLAB, "collect", "taps=5000", "dataset=terminated"]
    proc = subprocess.Popen(args, env=cli_env(outputs), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    path = outputs / "datasets" / "terminated.h5"
    assert wait_for_taps(path, 5, proc) >= 5
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode != 0
    (run,) = runs(outputs, "collect")
    assert run.info.status == "KILLED", err
    with open_dataset(path) as data:
        assert 0 < len(data) < 5000  # what was collected before the signal is kept


def test_sensor_randomization_gives_each_tap_its_own_reproducible_constants(outputs):
    """Domain randomisation: the taps' images change with the drawn constants, the poses do not, and
    resuming with other ranges is refused."""
    ranges = "sensor_randomization={membrane_sigma_mm:[1.2,2.6],drape_length_mm:[0.0,2.5]}"
    common = ["taps=6", "tracking.enabled=false", "sensor.noise_std=0"]
    touchlab(outputs, "collect", "dataset=plain", *common)
    touchlab(outputs, "collect", "dataset=randomized", ranges, *common)
    with open_dataset(outputs / "datasets" / "plain.h5") as plain, \
            open_dataset(outputs / "datasets" / "randomized.h5") as randomized:
        np.testing.assert_array_equal(plain.labels["r_mm"], randomized.labels["r_mm"])  # same poses
        touched = [k for k in range(6) if np.any(plain.images[k] != plain.images[k][0])]
        assert touched and all(np.any(plain.images[k] != randomized.images[k]) for k in touched)
    cfg = compose("collect", [ranges])
    ranges_of = collect_job.randomization_ranges(cfg)
    draws = [collect_job.draw_sensor(cfg, ranges_of, k) for k in range(50)]
    assert draws[3] == collect_job.draw_sensor(cfg, ranges_of, 3)  # reproducible from (seed, tap)
    sigmas = [d["membrane_sigma_mm"] for d in draws]
    assert 1.2 <= min(sigmas) < 1.5 and 2.3 < max(sigmas) <= 2.6
    proc = subprocess.run([TOUCHLAB, "collect", "dataset=randomized", "taps=8", *common[1:],
                           "sensor_randomization={membrane_sigma_mm:[1.0,3.0]}"],
                          capture_output=True, text=True, env=cli_env(outputs), timeout=120)
    assert proc.returncode == 2 and "another sensor config (differs in randomized)" in proc.stderr


@pytest.mark.parametrize("value, words", [
    ("{foo:[1,2]}", "sensor_randomization.foo: not a key of sensor=tactip_sim"),
    ("{membrane_sigma_mm:[3,2]}", "minimum must not exceed the maximum"),
    ("{output:[1,2]}", "sensor.output='pins' is not a number to vary"),
    ("5", "must map sensor keys to [low, high]"),
])
def test_bad_sensor_randomization_is_one_clear_error(outputs, value, words):
    proc = subprocess.run([TOUCHLAB, "collect", "taps=3", f"sensor_randomization={value}", "tracking.enabled=false"],
                          capture_output=True, text=True, env=cli_env(outputs), timeout=120)
    assert proc.returncode == 2 and words in proc.stderr, proc.stderr[-2000:]
