"""Every option of every plugin config group composes and instantiates to the right kind; the CLI's
config printing reads a user's config folder."""
import subprocess

import pytest

from conftest import TOUCHLAB, cli_env
from touchlab.cli import with_overrides
from touchlab.config import compose, tracking_uris
from hydra.utils import get_class

from touchlab.perception.base import PosePerception
from touchlab.plugins import KINDS, available_options, base_class, build, build_kind, load_plugins
from touchlab.rig import build_rig

load_plugins()

NEEDS_WORLD = {"robot", "sensor"}
NEEDS_INPUT = {("sensor", "replay"), ("sensor", "camera"),  # need a dataset / a device / a trained model:
               ("perception", "model"), ("perception", "pose_model"),  # built in their own tests
               ("policy", "learned"),
               ("object", "mesh")}                         # a mesh file: tests/test_objects3d.py writes one
CASES = [(kind, option) for kind in KINDS for option in available_options(kind)
         if (kind, option) not in NEEDS_INPUT]


def test_every_kind_has_options():
    for kind in ["object", "robot", "sensor", "model", "motion", "perception", "policy", "translator"]:
        assert available_options(kind), f"no options in conf/{kind}"


@pytest.mark.parametrize("kind,option", CASES, ids=[f"{k}={o}" for k, o in CASES])
def test_option_composes_and_instantiates(kind, option):
    job = {"model": "train", "policy": "follow", "perception": "follow",  # a job whose schema has the group
           "translator": "translate"}.get(kind, "collect")
    cfg = compose(job, [f"{kind}={option}"])
    assert cfg[kind] is not None
    if kind in NEEDS_WORLD:
        with build_rig(cfg) as rig:
            built = getattr(rig, kind)
            assert isinstance(built, base_class(kind))
            if kind == "sensor":
                frame = built.read()
                assert frame.shape == built.frame_shape and frame.dtype.name == "uint8"
    elif kind == "perception" and issubclass(get_class(cfg.perception["_target_"]), PosePerception):
        built = build(cfg.perception, PosePerception, kind="perception", surface=None)  # a 3-D follow's
        assert isinstance(built, PosePerception)
    else:
        built = build_kind(kind, cfg[kind], **({"contour": None} if kind == "perception" else {}))
        assert isinstance(built, base_class(kind))


def test_the_tracking_uris_of_a_sweep_are_read_from_its_overrides(monkeypatch):
    monkeypatch.delenv("MLFLOW_TRACKING_URI", raising=False)
    assert tracking_uris("follow", ["-m", "tracking.uri=http://a:1,http://b:2", "r_init_mm=0,1"]) == ["http://a:1", "http://b:2"]
    assert tracking_uris("follow", ["-m", "tracking.enabled=false"]) == []
    (default,) = tracking_uris("follow", ["-m", "r_init_mm=0,1"])
    assert default.startswith("sqlite:///") and default.endswith("/mlflow.db")
    monkeypatch.setenv("MLFLOW_TRACKING_URI", "http://team:5000")
    assert tracking_uris("train", []) == ["http://team:5000"]


MY_DISK = "_target_: touchlab.object.disk.Disk\nname: my_disk\ndiameter_mm: 30.0\nheight_mm: 5.0\n"


@pytest.mark.parametrize("argv", [["object=my_disk", "--cfg", "job"], ["--cfg", "hydra"], ["--info", "searchpath"]])
def test_cfg_and_info_print_with_a_users_config_folder(tmp_path, outputs, argv):
    """``--cfg job``, ``--cfg hydra`` and ``--info`` read ./touchlab_conf like a job does (its search path is
    an override Hydra's parser must see among the overrides, whatever flags surround them)."""
    (tmp_path / "touchlab_conf" / "object").mkdir(parents=True)
    (tmp_path / "touchlab_conf" / "object" / "my_disk.yaml").write_text(MY_DISK)
    proc = subprocess.run([TOUCHLAB, "show", *argv], capture_output=True, text=True, cwd=tmp_path,
                          env=cli_env(outputs), timeout=120)
    assert proc.returncode == 0, proc.stderr
    user = f"file://{(tmp_path / 'touchlab_conf').resolve().as_posix()}"
    if argv[-1] == "job":
        assert "name: my_disk" in proc.stdout and "diameter_mm: 30.0" in proc.stdout
    else:
        assert user in proc.stdout


@pytest.mark.parametrize(("argv", "expected"), [
    (["object=disk", "--cfg", "job"], ["SP", "object=disk", "--cfg", "job"]),
    (["--cfg", "job", "object=disk", "-m"], ["--cfg", "job", "SP", "object=disk", "-m"]),
    (["object=disk", "--info"], ["SP", "object=disk", "--info"]),
    (["--info"], ["SP", "--info"]),
    (["--info", "searchpath", "~object"], ["--info", "searchpath", "SP", "~object"]),
])
def test_extra_overrides_join_the_given_ones(argv, expected):
    assert with_overrides(argv, ["SP"]) == expected
