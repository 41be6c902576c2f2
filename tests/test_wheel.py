"""The built wheel, installed into a fresh venv outside the checkout, runs the jobs from an empty folder.

The wheel is built from a copy of the checkout's packaging files (nothing is written into the
checkout) and installed with ``--no-deps`` into a new venv. So that torch, MuJoCo and MLflow are not
installed again, the new venv sees the test's own environment's site-packages through a ``.pth``
file placed after its own: touchlab itself and its configs come from the wheel, the libraries from
the existing environment (whose ``.pth`` files, such as an editable touchlab's, are not processed).
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from conftest import REPO

pytestmark = [pytest.mark.slow, pytest.mark.integration]

PACKAGING = ["pyproject.toml", "setup.py", "README.md", "src", "conf"]


def _run(args: list[str], cwd: Path, env: dict[str, str], timeout: int = 600) -> str:
    proc = subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, f"{' '.join(args)} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return proc.stdout + proc.stderr


def test_the_wheel_runs_every_job_from_an_empty_folder_with_its_packaged_configs(tmp_path):
    source = tmp_path / "source"
    source.mkdir()
    for name in PACKAGING:
        if (REPO / name).is_dir():
            shutil.copytree(REPO / name, source / name, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
        else:
            shutil.copy2(REPO / name, source / name)
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "TOUCHLAB_OUTPUTS", "TOUCHLAB_CONF", "MLFLOW_TRACKING_URI", "MUJOCO_GL",
                        "PYOPENGL_PLATFORM")}
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", ".", "-w", str(tmp_path)],
         source, env)
    (wheel,) = tmp_path.glob("touchlab-*.whl")

    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)], tmp_path, env)
    python = venv / "bin" / "python"
    site = Path(_run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], tmp_path, env)
                .strip())
    (site / "zz_shared_environment.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    _run([str(python), "-m", "pip", "install", "-q", "--no-deps", "--ignore-installed", str(wheel)], tmp_path, env)

    work = tmp_path / "empty"
    work.mkdir()
    touchlab = str(venv / "bin" / "touchlab")
    packaged = site / "touchlab" / "conf"
    assert (packaged / "train.yaml").is_file() and (packaged / "sensor" / "tactip_sim.yaml").is_file()
    assert f"configs: {packaged}" in _run([touchlab, "--help"], work, env)  # not the checkout's conf/
    listing = _run([touchlab, "plugins"], work, env)
    assert "cnn_a, cnn_b, cnn_deep" in listing and "tactip_sim" in listing and "(BROKEN)" not in listing
    assert "task: edge_2d, edge_3d, edge_5d, surface_3d" in listing  # the packaged task group

    _run([touchlab, "collect", "taps=12", "dataset=train"], work, env)
    _run([touchlab, "collect", "taps=4", "dataset=test", "seed=1"], work, env)
    trained = _run([touchlab, "train", "dataset=train", "max_epochs=1", "batch_size=8"], work, env)
    model = next(line.split("model: ")[1].strip() for line in trained.splitlines() if "model: " in line)
    assert Path(model).is_relative_to(work / "outputs")
    _run([touchlab, "evaluate", f"model_path={model}", "dataset=test"], work, env)
    followed = _run([touchlab, "follow", f"model_path_tap={model}", "max_steps=3"], work, env)
    assert "[touchlab follow]" in followed
    outputs = work / "outputs"
    assert (outputs / "datasets" / "train.h5").is_file() and (outputs / "mlflow.db").is_file()
    assert {p.name for p in (outputs / "runs").iterdir()} >= {"collect", "train", "evaluate", "follow"}
