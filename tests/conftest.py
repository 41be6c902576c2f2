"""Shared test fixtures: an isolated outputs folder and MLflow store per test, headless rendering."""
import os
import signal
import sys
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

import touchlab  # noqa: E402,F401  (sets rendering defaults before mujoco is imported)

REPO = Path(__file__).resolve().parents[1]
TOUCHLAB = str(Path(sys.executable).with_name("touchlab"))


@pytest.fixture
def outputs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Point every job's outputs (and its default SQLite MLflow store) at a temp folder."""
    out = tmp_path / "outputs"
    monkeypatch.setenv("TOUCHLAB_OUTPUTS", str(out))
    monkeypatch.delenv("MLFLOW_TRACKING_URI", raising=False)
    return out


def cli_env(outputs: Path) -> dict[str, str]:
    """Environment for running the ``touchlab`` command in a subprocess against ``outputs``."""
    env = dict(os.environ)
    env["TOUCHLAB_OUTPUTS"] = str(outputs)
    env.pop("MLFLOW_TRACKING_URI", None)
    return env


@pytest.fixture(scope="module")
def disk():
    """The paper's 105 mm disk."""
    from touchlab.object.disk import Disk

    return Disk()


@pytest.fixture(scope="module")
def world(disk):
    """A MuJoCo world holding the disk and the sensor body."""
    from touchlab.world import World

    with World(disk) as w:
        yield w


@pytest.fixture(autouse=True)
def signal_handlers_restored():
    """Every test starts with Ctrl-C delivered and leaves SIGINT and SIGTERM as it found them (a job run in-process
    installs touchlab's handlers). A test run started in the background (``pytest &``, nohup) has SIGINT
    ignored, which every child process inherits, so a stop test's Ctrl-C would be ignored by its job."""
    if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    handlers = {signum: signal.getsignal(signum) for signum in (signal.SIGINT, signal.SIGTERM)}
    yield
    for signum, handler in handlers.items():
        signal.signal(signum, handler)


@pytest.fixture(autouse=True)
def torch_threads_restored():
    """Every test leaves torch's thread count as it found it (``threads=`` and ``deterministic=true`` set it)."""
    import torch

    threads = torch.get_num_threads()
    yield
    torch.set_num_threads(threads)


@pytest.fixture
def register_options():
    """``register_config_dir`` whose options leave Hydra's ConfigStore again after the test (later tests
    list the groups' options)."""
    from hydra.core.config_store import ConfigStore

    from touchlab.plugins import register_config_dir

    added: list[str] = []

    def register(path: Path, **kwargs) -> list[str]:
        names = register_config_dir(path, **kwargs)
        added.extend(names)
        return names

    yield register
    repo = ConfigStore.instance().repo
    for name in added:
        group, option = name.split("/")
        repo[group].pop(f"{option}.yaml", None)
