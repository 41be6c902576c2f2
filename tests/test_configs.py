"""Every option of every plugin config group composes and instantiates to the right kind."""
import pytest

from touchlab.config import compose, tracking_uris
from touchlab.plugins import KINDS, available_options, base_class, build_kind, load_plugins
from touchlab.rig import build_rig

load_plugins()

NEEDS_WORLD = {"robot", "sensor"}
NEEDS_INPUT = {("sensor", "replay"), ("sensor", "camera"),  # need a dataset / a device / a trained model:
               ("perception", "model")}                    # built in their own tests
CASES = [(kind, option) for kind in KINDS for option in available_options(kind)
         if (kind, option) not in NEEDS_INPUT]


def test_every_kind_has_options():
    for kind in ["object", "robot", "sensor", "model", "motion", "perception", "policy"]:
        assert available_options(kind), f"no options in conf/{kind}"


@pytest.mark.parametrize("kind,option", CASES, ids=[f"{k}={o}" for k, o in CASES])
def test_option_composes_and_instantiates(kind, option):
    job = {"model": "train", "policy": "follow", "perception": "follow"}.get(kind, "collect")  # a job whose schema has the group
    cfg = compose(job, [f"{kind}={option}"])
    assert cfg[kind] is not None
    if kind in NEEDS_WORLD:
        with build_rig(cfg) as rig:
            built = getattr(rig, kind)
            assert isinstance(built, base_class(kind))
            if kind == "sensor":
                frame = built.read()
                assert frame.shape == built.frame_shape and frame.dtype.name == "uint8"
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
