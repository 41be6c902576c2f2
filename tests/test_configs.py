"""Every option of every plugin config group composes and instantiates to the right kind."""
import pytest

from touchlab.config import compose
from touchlab.plugins import KINDS, available_options, base_class, build_kind, load_plugins
from touchlab.rig import build_rig

load_plugins()

NEEDS_WORLD = {"robot", "sensor"}
NEEDS_INPUT = {("sensor", "replay"), ("sensor", "camera")}  # need a dataset / a device: built in their own tests
CASES = [(kind, option) for kind in KINDS for option in available_options(kind)
         if (kind, option) not in NEEDS_INPUT]


def test_every_kind_has_options():
    for kind in ["object", "robot", "sensor", "model", "policy"]:
        assert available_options(kind), f"no options in conf/{kind}"


@pytest.mark.parametrize("kind,option", CASES, ids=[f"{k}={o}" for k, o in CASES])
def test_option_composes_and_instantiates(kind, option):
    job = {"model": "train"}.get(kind, "collect")
    prefix = "+" if kind == "policy" else ""
    cfg = compose(job, [f"{prefix}{kind}={option}"])
    assert cfg[kind] is not None
    if kind in NEEDS_WORLD:
        with build_rig(cfg) as rig:
            built = getattr(rig, kind)
            assert isinstance(built, base_class(kind))
            if kind == "sensor":
                frame = built.read()
                assert frame.shape == built.image_shape and frame.dtype.name == "uint8"
    else:
        built = build_kind(kind, cfg[kind])
        assert isinstance(built, base_class(kind))
