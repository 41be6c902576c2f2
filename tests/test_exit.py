"""How jobs end: objects frozen for a fast interpreter exit (a later job in the process unfreezes them),
and a stopped job's one line instead of a traceback."""
from __future__ import annotations

import gc
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from conftest import TOUCHLAB, cli_env
from test_pipeline import runs, wait_for_taps
from touchlab.cli import main, resume_hint, stop_line
from touchlab.dataset import open_dataset
from touchlab.jobs import follow


def test_each_job_starts_unfrozen_and_ends_frozen(outputs, monkeypatch: pytest.MonkeyPatch) -> None:
    frozen_during_job = []
    monkeypatch.setattr(follow, "run", lambda cfg: frozen_during_job.append(gc.get_freeze_count()))
    try:
        gc.freeze()  # as a worker process is after its previous job
        for _ in range(2):
            assert main(["follow", "perception=oracle", "tracking.enabled=false"]) == 0
            assert gc.get_freeze_count() > 0  # exit skips the collection of everything alive
        assert frozen_during_job == [0, 0]  # nothing stays uncollectable while a job runs
    finally:
        gc.unfreeze()


@pytest.mark.integration
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_stopped_job_prints_one_line_naming_its_killed_run_and_no_traceback(outputs, signum: int) -> None:
    proc = subprocess.Popen([TOUCHLAB, "collect", "taps=5000", "dataset=stopped"], env=cli_env(outputs),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    assert wait_for_taps(outputs / "datasets" / "stopped.h5", 3, proc) >= 3
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signum, err[-3000:]
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err[-3000:]
    (run,) = runs(outputs, "collect")
    assert run.info.status == "KILLED"
    lines = [line for line in err.splitlines() if line.startswith("touchlab collect: ")]
    assert len(lines) == 1, err[-3000:]
    match = re.fullmatch(rf"touchlab collect: stopped by {signal.Signals(signum).name}; what was written so far is "
                         r"kept \(run folder (\S+)\); MLflow run (\w+) ended KILLED in (\S+); "
                         r"run the same command again to resume where it stopped", lines[0])
    assert match, lines[0]
    assert Path(match[1]) == Path(run.data.tags["touchlab.run_dir"]) and Path(match[1]).is_dir()
    assert match[2] == run.info.run_id and match[3] == f"sqlite:///{outputs}/mlflow.db"
    assert not [line for line in err.splitlines() if "MLflow run" in line and line not in lines]  # no second line
    with open_dataset(outputs / "datasets" / "stopped.h5") as data:
        assert 0 < len(data) < 5000  # what was collected before the signal is kept


def test_the_stop_line_says_how_each_job_resumes() -> None:
    assert resume_hint("train", OmegaConf.create({"resume": True})) == \
        "run the same command again to continue from the last checkpoint"
    assert "resume=true" in resume_hint("train", OmegaConf.create({"resume": False}))
    assert "reuse the datasets and models" in resume_hint("reproduce", OmegaConf.create({}))
    assert resume_hint("follow", OmegaConf.create({})) is None
    assert stop_line("follow", None, None).endswith("before the job started; nothing was written")


FINALISER_STOP = """
import os, signal, sys, time
from touchlab import interrupts
interrupts.install()
class Freed:
    def __del__(self):
        os.kill(os.getpid(), signal.SIGNUM)  # its handler runs here, where Python drops what it raises
        time.sleep(0.05)
try:
    Freed()
    time.sleep(10)
    print("ran on")
except KeyboardInterrupt:
    interrupts.acknowledge()
    print("stopped", file=sys.stderr)
"""


@pytest.mark.parametrize("name", ["SIGTERM", "SIGINT"])
def test_an_interrupt_dropped_in_a_finaliser_stops_the_job_later_and_prints_nothing(name: str) -> None:
    done = subprocess.run([sys.executable, "-c", FINALISER_STOP.replace("SIGNUM", name)], capture_output=True,
                          text=True, timeout=60)
    assert done.stdout == "" and done.stderr == "stopped\n", done.stderr[-3000:]
