"""Crash safety: a SIGKILLed training resumes from its last checkpoint in the same MLflow run, and a
SIGKILLed job's run is not left RUNNING."""
import re
import signal
import subprocess
import time
from pathlib import Path

import mlflow
import pytest
import torch

from conftest import TOUCHLAB, cli_env
from test_pipeline import runs, touchlab

pytestmark = pytest.mark.integration

EPOCHS = 8
TRAIN = ["train", "dataset=tiny", "resume=true", f"max_epochs={EPOCHS}", f"patience={EPOCHS}", "batch_size=8",
         "log_mlflow_model=false"]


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
    touchlab(outputs, "collect", "taps=40", "dataset=tiny", "tracking.enabled=false")
    folder = outputs / "checkpoints" / "cnn_a-tiny"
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
    client = mlflow.MlflowClient()
    final = client.get_metric_history(run.info.run_id, "epochs")
    assert [m.value for m in final] == [EPOCHS]
    val_steps = {m.step for m in client.get_metric_history(run.info.run_id, "val_loss")}
    assert len(val_steps) == EPOCHS  # one validation per epoch, before and after the kill
    assert not folder.exists()  # a completed training clears its checkpoints: the next resume starts afresh
