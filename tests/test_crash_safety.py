"""Crash safety: a SIGKILLed training resumes from its last checkpoint in the same MLflow run, a
SIGTERMed training ends KILLED, and a SIGKILLed job's run is not left RUNNING."""
import os
import re
import signal
import socket
import subprocess
import time
from pathlib import Path

import mlflow
import numpy as np
import pytest
import torch

from conftest import TOUCHLAB, cli_env
from touchlab.dataset import DatasetWriter
from test_pipeline import runs, touchlab

pytestmark = pytest.mark.integration

EPOCHS = 8
TRAIN = ["train", "dataset=tiny", "resume=true", f"max_epochs={EPOCHS}", f"patience={EPOCHS}", "batch_size=8",
         "log_mlflow_model=false"]


def tiny_dataset(path: Path, taps: int = 40, frames: int = 3) -> Path:
    """Random 128×128 taps with labels: enough for epochs of a fraction of a second, without a collection."""
    rng = np.random.default_rng(0)
    with DatasetWriter(path, (128, 128), frames, planned_taps=taps, attrs={"seed": 0, "object": "disk"}) as writer:
        for k in range(taps):
            writer.write_tap(rng.integers(0, 256, (frames, 128, 128), dtype=np.uint8),
                             dict(r_mm=rng.uniform(-6, 9), theta_deg=rng.uniform(-45, 45), roll_deg=0.0,
                                  pitch_deg=0.0, depth_mm=5.0, contour_index=0, object="disk"))
    return path


def wait_for_checkpoint(path: Path, proc: subprocess.Popen, timeout: float = 240) -> int:
    """Poll until ``path`` is a loadable checkpoint written by ``proc``; returns its (0-based) epoch."""
    deadline = time.time() + timeout
    while time.time() < deadline and proc.poll() is None:
        if path.is_file():
            try:
                return int(torch.load(path, map_location="cpu", weights_only=False)["epoch"])
            except Exception:  # mid-write: try again
                pass
        time.sleep(0.05)
    raise AssertionError(f"{path} did not appear (the training exited with {proc.poll()})")


def test_a_killed_training_resumes_from_its_last_checkpoint_in_the_same_run(outputs):
    tiny_dataset(outputs / "datasets" / "tiny.h5")
    folder = outputs / "checkpoints" / "cnn_a-edge_2d-tiny"
    proc = subprocess.Popen([TOUCHLAB, *TRAIN], env=cli_env(outputs), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    wait_for_checkpoint(folder / "last.ckpt", proc)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    killed_at = int(torch.load(folder / "last.ckpt", map_location="cpu", weights_only=False)["epoch"])
    assert killed_at < EPOCHS - 1, "the training finished before it was killed"
    (killed,) = runs(outputs, "train")
    assert "epochs" not in killed.data.metrics

    resumed = touchlab(outputs, *TRAIN)
    epochs_run = [int(n) for n in re.findall(r"epoch\s+(\d+)/", resumed.stdout)]
    assert f"resuming from {folder / 'last.ckpt'}" in resumed.stdout
    assert epochs_run == list(range(killed_at + 2, EPOCHS + 1)), resumed.stdout

    (run,) = runs(outputs, "train")
    assert run.info.run_id == killed.info.run_id and run.info.status == "FINISHED"
    assert "touchlab.failure" not in run.data.tags  # marked FAILED as dead at the start, then resumed
    client = mlflow.MlflowClient()
    final = client.get_metric_history(run.info.run_id, "epochs")
    assert [m.value for m in final] == [EPOCHS]
    val_steps = {m.step for m in client.get_metric_history(run.info.run_id, "val_loss")}
    assert len(val_steps) == EPOCHS  # one validation per epoch, before and after the kill
    assert not folder.exists()  # a completed training clears its checkpoints: the next resume starts afresh


def test_a_training_stopped_with_sigterm_ends_killed_in_mlflow(outputs):
    """Lightning catches the KeyboardInterrupt SIGTERM raises and exits; the run is still KILLED, not FAILED."""
    tiny_dataset(outputs / "datasets" / "tiny.h5")
    proc = subprocess.Popen([TOUCHLAB, *TRAIN], env=cli_env(outputs), stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    wait_for_checkpoint(outputs / "checkpoints" / "cnn_a-edge_2d-tiny" / "last.ckpt", proc)  # the first epoch is done
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode != 0, "the training finished before the signal"
    (run,) = runs(outputs, "train")
    assert run.info.status == "KILLED", err[-3000:]
    assert "touchlab train: stopped by SIGTERM; what was written so far is kept" in err and "Traceback" not in err


def test_runs_left_running_by_dead_processes_are_failed_and_live_ones_kept(outputs):
    from touchlab.tracking import fail_dead_runs

    mlflow.set_tracking_uri(f"sqlite:///{outputs}/mlflow.db")
    experiment = mlflow.set_experiment("reaper")
    dead = subprocess.Popen(["true"])
    dead.wait()
    client = mlflow.MlflowClient()
    host = socket.gethostname()

    def running(pid: int, job: str = "follow", on: str = host) -> str:
        tags = {"touchlab.job": job, "touchlab.pid": str(pid), "touchlab.host": on}
        return client.create_run(experiment.experiment_id, tags=tags).info.run_id

    gone, alive = running(dead.pid), running(os.getppid())
    other_job, other_host = running(dead.pid, job="train"), running(dead.pid, on="elsewhere")
    assert fail_dead_runs(experiment.experiment_id, "follow") == [gone]
    status = {run_id: client.get_run(run_id).info.status for run_id in (gone, alive, other_job, other_host)}
    assert status == {gone: "FAILED", alive: "RUNNING", other_job: "RUNNING", other_host: "RUNNING"}
    assert f"process {dead.pid}" in client.get_run(gone).data.tags["touchlab.failure"]


def test_a_sigkilled_follow_run_is_marked_failed_by_the_next_follow(outputs):
    args = [TOUCHLAB, "follow", "perception=oracle", "max_steps=100000", "object=spiral"]
    proc = subprocess.Popen(args, env=cli_env(outputs), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    started = []
    while not started and time.time() < deadline and proc.poll() is None:
        try:
            started = runs(outputs, "follow")
        except Exception:  # store or experiment not created yet
            pass
        time.sleep(0.2)
    assert started, "the follow run did not start"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    (killed,) = runs(outputs, "follow")
    assert killed.info.status == "RUNNING" and killed.data.tags["touchlab.pid"] == str(proc.pid)

    touchlab(outputs, "follow", "perception=oracle", "max_steps=2")
    status = {run.info.run_id: run.info.status for run in runs(outputs, "follow")}
    assert len(status) == 2 and status.pop(killed.info.run_id) == "FAILED"
    assert list(status.values()) == ["FINISHED"]


def test_a_damaged_checkpoint_is_one_clear_error(tmp_path):
    from touchlab.errors import TouchlabError
    from touchlab.jobs.train import _check_loadable

    damaged = tmp_path / "last.ckpt"
    damaged.write_bytes(b"PK\x03\x04 half a checkpoint")
    with pytest.raises(TouchlabError, match=f"cannot resume from {damaged}.*delete {tmp_path} to train afresh"):
        _check_loadable(damaged)


def start_long_sweep(outputs: Path, log: Path) -> tuple[subprocess.Popen, list]:
    """A two-job oracle follow sweep that runs for minutes, in its own session, once its parent and both
    children are RUNNING: (its process, those three runs)."""
    args = [TOUCHLAB, "follow", "-m", "perception=oracle", "max_steps=100000", "object=spiral", "policy.step_mm=0.3",
            "r_init_mm=0,1", "hydra.launcher.n_jobs=2"]  # two workers on any machine: both children run at once
    outputs.mkdir(parents=True, exist_ok=True)
    assert runs(outputs, "follow") == []  # create the store now: polling a fresh one while the sweep creates it
    # races two schema migrations (MLflow's alembic), which breaks the store for both
    with open(log, "w") as stderr:
        proc = subprocess.Popen(args, env=cli_env(outputs), stdout=subprocess.DEVNULL, stderr=stderr,
                                start_new_session=True)
    deadline = time.time() + 180
    started = []
    while len(started) < 3 and time.time() < deadline and proc.poll() is None:
        try:
            started = runs(outputs, "follow")
        except Exception:  # store or experiment not created yet
            pass
        time.sleep(0.2)
    assert len(started) == 3, f"the parent and both child runs did not start: {log.read_text()[-3000:]}"
    assert {run.info.status for run in started} == {"RUNNING"}
    return proc, started


@pytest.mark.slow
def test_a_sigkilled_sweep_leaves_no_run_running_after_the_next_sweep(outputs):
    proc, started = start_long_sweep(outputs, outputs.parent / "killed_sweep.log")
    os.killpg(proc.pid, signal.SIGKILL)  # the launcher and its joblib workers, as when a node dies
    proc.wait()

    touchlab(outputs, "follow", "-m", "perception=oracle", "max_steps=2", "r_init_mm=0,1")
    status = {run.info.run_id: run.info.status for run in runs(outputs, "follow")}
    assert len(status) == 6
    assert sorted(status[run.info.run_id] for run in started) == ["FAILED"] * 3
    assert sorted(status.values()) == ["FAILED"] * 3 + ["FINISHED"] * 3


@pytest.mark.slow
def test_a_sigtermed_sweep_ends_its_parent_killed_without_a_traceback(outputs):
    log = outputs.parent / "stopped_sweep.log"
    proc, _ = start_long_sweep(outputs, log)
    os.killpg(proc.pid, signal.SIGTERM)  # the launcher and its workers, as a scheduler's time limit does
    proc.wait(timeout=120)
    err = log.read_text()
    assert "Traceback" not in err, err[-3000:]
    parent = [run for run in runs(outputs, "follow") if "mlflow.parentRunId" not in run.data.tags]
    assert [run.info.status for run in parent] == ["KILLED"], err[-3000:]
    stop = [line for line in err.splitlines() if "stopped by SIGTERM" in line or "multirun parent" in line
            and "KILLED" in line]
    assert stop == [f"touchlab follow: the sweep stopped by SIGTERM; what its jobs wrote so far is kept in their "
                    f"run folders; multirun parent MLflow run {parent[0].info.run_id} ended KILLED in "
                    f"{stop[0].rsplit(' in ', 1)[-1]}"], err[-3000:]
