"""A real ``mlflow server`` (SQLite backend in a temp folder) as the tracking store of a parallel sweep."""
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest
from mlflow.tracking import MlflowClient

from conftest import TOUCHLAB, cli_env
from test_pipeline import touchlab

pytestmark = pytest.mark.integration

MLFLOW = str(Path(sys.executable).with_name("mlflow"))


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def mlflow_server(tmp_path):
    """``http://127.0.0.1:PORT`` of a server started for the test and stopped after it."""
    port = free_port()
    log = open(tmp_path / "server.log", "w")
    proc = subprocess.Popen([MLFLOW, "server", "--backend-store-uri", f"sqlite:///{tmp_path}/mlflow.db",
                             "--default-artifact-root", str(tmp_path / "artifacts"), "--host", "127.0.0.1",
                             "--port", str(port), "--workers", "1"], stdout=log, stderr=subprocess.STDOUT)
    uri = f"http://127.0.0.1:{port}"
    try:
        deadline = time.time() + 120
        while True:
            try:
                urllib.request.urlopen(f"{uri}/health", timeout=2).read()
                break
            except OSError:
                assert proc.poll() is None and time.time() < deadline, (tmp_path / "server.log").read_text()
                time.sleep(0.3)
        yield uri
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        log.close()


def check_sweep(outputs: Path, uri: str, sweeps_before: int = 0) -> None:
    """A 4-job parallel follow sweep tracked at ``uri``: one FINISHED parent, 4 complete FINISHED children."""
    touchlab(outputs, "follow", "-m", "perception=oracle", "r_init_mm=-2,-1,1,2", "max_steps=6",
             f"tracking.uri={uri}", "hydra.launcher.n_jobs=2")
    client = MlflowClient(uri)
    experiment = client.get_experiment_by_name("follow")
    parents = client.search_runs([experiment.experiment_id], "tags.`touchlab.multirun` = 'true'",
                                 order_by=["attributes.start_time DESC"])
    assert len(parents) == sweeps_before + 1
    parent = parents[0]
    children = client.search_runs([experiment.experiment_id], f"tags.mlflow.parentRunId = '{parent.info.run_id}'")
    assert parent.info.status == "FINISHED" and parent.data.metrics["children"] == 4
    assert sorted(float(c.data.params["r_init_mm"]) for c in children) == [-2, -1, 1, 2]
    for child in children:
        assert child.info.status == "FINISHED"
        assert child.data.metrics["steps"] == 6
        assert len(client.get_metric_history(child.info.run_id, "true_r_mm")) == 6
        assert {"steps.csv", "trajectory.png", "config.yaml"} <= {a.path for a in client.list_artifacts(child.info.run_id)}


@pytest.mark.slow  # a server and a 2-worker sweep: over a minute (CI runs the slow tier)
def test_a_parallel_sweep_against_a_server_loses_no_run(outputs, mlflow_server):
    check_sweep(outputs, mlflow_server)


@pytest.mark.slow
def test_a_parallel_sweep_against_the_local_store_loses_no_run(outputs):
    check_sweep(outputs, f"sqlite:///{outputs}/mlflow.db")  # a new store: made before the workers start
    check_sweep(outputs, f"sqlite:///{outputs}/mlflow.db", sweeps_before=1)  # the parent made beside the workers


def test_an_unreachable_server_stops_a_sweep_before_any_worker_starts(outputs):
    uri = f"http://127.0.0.1:{free_port()}"
    proc = subprocess.run([TOUCHLAB, "follow", "-m", "perception=oracle", "max_steps=6", "r_init_mm=-1,1",
                           f"tracking.uri={uri}", "hydra.launcher.n_jobs=2"],
                          capture_output=True, text=True, env=cli_env(outputs), timeout=120)
    assert proc.returncode == 2
    assert f"MLflow server at tracking.uri={uri} is unreachable" in proc.stderr
    assert "Launching" not in proc.stdout + proc.stderr  # no job was launched
    assert not list(outputs.rglob("steps.csv"))


def test_an_unreachable_server_fails_at_once_before_any_work(outputs):
    uri = f"http://127.0.0.1:{free_port()}"
    began = time.time()
    proc = subprocess.run([TOUCHLAB, "follow", "perception=oracle", "max_steps=6", f"tracking.uri={uri}"],
                          capture_output=True, text=True, env=cli_env(outputs), timeout=120)
    assert proc.returncode == 2
    assert f"MLflow server at tracking.uri={uri} is unreachable" in proc.stderr
    assert time.time() - began < 30
    assert not list(outputs.rglob("steps.csv")) and not list(outputs.rglob("trajectory.png"))
