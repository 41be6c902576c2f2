"""Property-based checks: bad config values and bad object outlines always give one clear TouchlabError."""
import copy
import math
from dataclasses import dataclass
from typing import List, Optional

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from omegaconf import OmegaConf
from shapely.geometry import Polygon

from touchlab.config import check_overrides, compose, set_value
from touchlab.errors import TouchlabError
from touchlab.object.planar import PlanarObject
from touchlab.schema import SCHEMAS, check_config, check_schema, integer, number, one_of
from touchlab.validate import check_number, check_range

CONFIGS = {job: compose(job, ["perception=oracle"] if job == "follow" else []) for job in SCHEMAS}
PROPERTY = settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# (job, key): the allowed values as (lo, hi, integer, lo excluded, hi excluded); null is allowed for optional keys.
NUMERIC = {
    ("collect", "taps"): (1, None, True, False, False),
    ("collect", "frames_kept"): (1, None, True, False, False),
    ("collect", "tilt_jitter_deg"): (0, 10, False, False, False),
    ("collect", "preview_taps"): (0, None, True, False, False),
    ("collect", "seed"): (0, None, True, False, False),
    ("train", "val_fraction"): (0, 1, False, True, True),
    ("train", "max_epochs"): (1, None, True, False, False),
    ("train", "patience"): (1, None, True, False, False),
    ("train", "batch_size"): (1, None, True, False, False),
    ("train", "lr"): (0, None, False, True, False),
    ("train", "decay"): (0, None, False, False, False),
    ("follow", "max_offset_mm"): (0, None, False, True, False),
    ("follow", "end_tolerance_mm"): (0, None, False, True, False),
    ("follow", "arrow_every"): (1, None, True, False, False),
    ("evaluate", "central_band_mm"): (0, None, False, True, False),
    ("evaluate", "moving_average_points"): (1, None, True, False, False),
    ("evaluate", "batch_size"): (1, None, True, False, False),
    ("show", "normals_every_mm"): (0, None, False, True, False),
    ("show", "render_size_px"): (16, 4096, True, False, False),
    ("show", "tap.r_mm"): (-20, 20, False, False, False),
    ("reproduce", "preset.train_taps"): (10, None, True, False, False),
    ("reproduce", "preset.test_taps"): (1, None, True, False, False),
    ("calibrate", "hold_frames"): (0, 100, True, False, False),
    ("calibrate", "max_evaluations"): (1, None, True, False, False),
    ("calibrate", "quiver_contacts"): (0, None, True, False, False),
    ("calibrate", "tap_frames.frames_kept"): (1, 100, True, False, False),
    ("calibrate", "weights.frame"): (0, None, False, False, False),
    ("calibrate", "weights.hysteresis"): (0, None, False, False, False),
    ("transfer", "labelled_taps"): (1, 200, True, False, False),
    ("transfer", "sim_taps"): (10, None, True, False, False),
    ("translate", "max_taps"): (2, None, True, False, False),
    ("translate", "val_fraction"): (0, 1, False, True, True),
    ("translate", "epochs"): (1, None, True, False, False),
    ("translate", "shift_augmentation"): (0, 0.5, False, False, True),
    ("calibrate-real", "taps"): (1, 200, True, False, False),
    ("calibrate-real", "max_evaluations"): (1, None, True, False, False),
    ("calibrate-real", "compare.rest_taps"): (1, None, True, False, False),
    ("calibrate-real", "compare.radius_px"): (0, None, False, True, False),
    ("calibrate-real", "weights.image"): (0, None, False, False, False),
}
OPTIONAL = {("train", "shift_augmentation"): (0, 0.5, False, False, True),
            ("train", "ema_decay"): (0, 1, False, True, True),
            ("train", "threads"): (1, None, True, False, False),
            ("follow", "max_steps"): (1, None, True, False, False),
            ("follow", "threads"): (1, None, True, False, False)}
RANGES = [("collect", "r_range_mm"), ("collect", "theta_range_deg")]

def _numeric(text: str) -> bool:
    """Whether OmegaConf reads this string as a number (a typed number key takes ``'5'`` as 5)."""
    try:
        float(text)
    except ValueError:
        return False
    return True


NOT_A_NUMBER = st.one_of(st.text(max_size=6).filter(lambda t: not _numeric(t)), st.booleans(), st.just(math.nan),
                         st.just(math.inf), st.just(-math.inf), st.lists(st.integers(), max_size=3))


def out_of_range(lo, hi, integer, open_lo, open_hi) -> st.SearchStrategy:
    """Numbers just outside (or on an excluded edge of) the allowed values, and fractions for integer keys."""
    options = [NOT_A_NUMBER]
    if lo is not None:
        options.append(st.floats(max_value=lo, exclude_max=not open_lo, allow_nan=False, allow_infinity=False))
        options.append(st.integers(max_value=math.ceil(lo) - (0 if open_lo else 1)))
    if hi is not None:
        options.append(st.floats(min_value=hi, exclude_min=not open_hi, allow_nan=False, allow_infinity=False))
    if integer:
        start = 1 if lo is None else lo + 1
        options.append(st.integers(start, start + 1000).map(lambda n: n + 0.5))
    return st.one_of(options)


BAD = [(job, key, out_of_range(*spec)) for (job, key), spec in NUMERIC.items()]
BAD += [(job, key, out_of_range(*spec).filter(lambda v: v is not None)) for (job, key), spec in OPTIONAL.items()]
BAD_RANGE = st.one_of(
    st.tuples(st.floats(-20, 20), st.floats(-20, 20)).filter(lambda p: p[0] > p[1]).map(list),
    st.lists(st.floats(-20, 20), min_size=0, max_size=4).filter(lambda v: len(v) != 2),
    st.tuples(NOT_A_NUMBER, st.floats(-5, 5)).map(list),
    NOT_A_NUMBER,
)
BAD += [(job, key, BAD_RANGE) for job, key in RANGES]
BAD += [("follow", "r_init_mm", st.floats(15, 1e6) | st.floats(-1e6, -15) | NOT_A_NUMBER)]


def checked(job: str, key: str, value: object) -> None:
    """The job's config with ``key=value`` set as the command line sets it, then checked against its schema."""
    cfg = copy.deepcopy(CONFIGS[job])
    set_value(job, cfg, key, value)
    check_config(job, cfg)


def test_the_default_configs_pass():
    for job in SCHEMAS:
        check_config(job, CONFIGS[job])


@PROPERTY
@given(st.data())
def test_a_bad_config_value_gives_one_clear_error_naming_the_key(data):
    job, key, values = data.draw(st.sampled_from(BAD), label="key")
    value = data.draw(values, label="value")
    with pytest.raises(TouchlabError) as error:
        checked(job, key, value)
    assert f"{key.split('.')[-1]}" in str(error.value)
    assert "must" in str(error.value)


def test_errors_name_the_value_and_the_allowed_range():
    with pytest.raises(TouchlabError, match=r"^lr=0.0: must be a number > 0$"):
        checked("train", "lr", 0)
    with pytest.raises(TouchlabError, match=r"^val_fraction=1.5: must be a number in \(0, 1\)$"):
        checked("train", "val_fraction", 1.5)
    with pytest.raises(TouchlabError, match=r"^taps=-3: must be an integer ≥ 1$"):
        checked("collect", "taps", -3)
    with pytest.raises(TouchlabError, match=r"^policy.step_mm=0: must be a number > 0$"):
        checked("follow", "policy.step_mm", 0)
    assert check_number("k", 3, 1, 5, integer=True) == 3 and check_range("k", [1, 2]) == (1.0, 2.0)


@dataclass
class Tiny:
    """A schema of the shapes the job schemas use."""

    steps: int = integer(1, default=3)
    offset_mm: float = number("-limit_mm", "limit_mm", open_lo=True, open_hi=True, default=0.0)
    limit_mm: float = number(0, open_lo=True, default=5.0)
    gains: List[float] = number(0, 1, default=[0.5, 1.0])
    threads: Optional[int] = integer(1, default=None)
    mode: str = one_of(("a", "b"), default="a")


@pytest.mark.parametrize(("key", "value", "message"), [
    ("steps", 0, r"^steps=0: must be an integer ≥ 1$"),
    ("offset_mm", 5, r"^offset_mm=5.0: must be a number in \(-5, 5\)$"),  # a bound naming another key
    ("offset_mm", -4.99, None),
    ("limit_mm", 0, r"^limit_mm=0.0: must be a number > 0$"),
    ("gains", [0.5, 1.5], r"^gains=1.5: must be a number in \[0, 1\]$"),  # each item of a list
    ("threads", None, None),  # an Optional key may be null
    ("threads", 0, r"^threads=0: must be an integer ≥ 1$"),
    ("mode", "c", r"^mode='c': must be one of a, b$"),
])
def test_the_range_checker_names_the_key_the_value_and_the_allowed_values(key, value, message):
    cfg = OmegaConf.structured(Tiny)
    cfg[key] = value
    if message is None:
        check_schema(Tiny, cfg)
    else:
        with pytest.raises(TouchlabError, match=message):
            check_schema(Tiny, cfg)


def test_a_value_the_schema_types_otherwise_is_refused_with_the_type_and_the_default():
    cfg = copy.deepcopy(CONFIGS["train"])
    with pytest.raises(TouchlabError, match=r"^max_epochs=2.5: must be an integer \(the train default is 6\)$"):
        set_value("train", cfg, "max_epochs", 2.5)
    with pytest.raises(TouchlabError, match=r"^threads='x': must be an integer or null \(the train default is null\)$"):
        set_value("train", cfg, "threads", "x")
    with pytest.raises(TouchlabError, match=r"^max_epoch: not a key of the train config \(did you mean max_epochs\?\)$"):
        set_value("train", cfg, "max_epoch", 3)


def vertices(min_size=3, max_size=8):
    return st.lists(st.tuples(st.floats(-0.05, 0.05), st.floats(-0.05, 0.05)), min_size=min_size, max_size=max_size)


BOWTIE = st.tuples(st.floats(0.005, 0.05), st.floats(0.005, 0.05)).map(
    lambda ab: Polygon([(0, 0), (ab[0], ab[1]), (ab[0], 0), (0, ab[1])]))
NON_FINITE = st.tuples(vertices(), st.integers(0, 7), st.sampled_from([math.nan, math.inf, -math.inf])).map(
    lambda t: [(t[2], p[1]) if i == t[1] % len(t[0]) else p for i, p in enumerate(t[0])])
TOO_FEW = vertices(0, 2) | st.tuples(st.floats(-0.05, 0.05), st.floats(-0.05, 0.05)).map(lambda p: [p] * 4)
COLLINEAR = st.tuples(st.floats(-1, 1), st.lists(st.floats(0.001, 0.05), min_size=3, max_size=6, unique=True)).map(
    lambda t: [(x, t[0] * x) for x in t[1]])
WRONG_SHAPE = st.lists(st.floats(-0.05, 0.05), min_size=1, max_size=6) | st.just("square") | st.integers()
BAD_OUTLINES = st.one_of(BOWTIE, BOWTIE.map(lambda p: np.asarray(p.exterior.coords)), NON_FINITE, TOO_FEW,
                         COLLINEAR, COLLINEAR.map(Polygon), WRONG_SHAPE)


@PROPERTY
@given(BAD_OUTLINES)
def test_a_bad_outline_gives_one_clear_error(outline):
    with pytest.raises(TouchlabError, match=r"outline of 'bad'"):
        PlanarObject(outline, height=0.01, name="bad")


def test_a_vertex_list_is_an_outline():
    square = PlanarObject([(0, 0), (0.02, 0), (0.02, 0.02), (0, 0.02)], height=0.01, name="square")
    assert square.outline.area == pytest.approx(4e-4)


@pytest.mark.parametrize(("job", "override", "message"), [
    ("follow", "arow_every=3", r"^arow_every: not a key of the follow config \(did you mean arrow_every\?\)$"),
    ("follow", "sensor.nois_std=1", r"did you mean sensor\.noise_std\?"),
    ("follow", "+fooo=1", r"^\+fooo: the follow config has no key 'fooo'"),
    ("follow", "video=abc", r"^video='abc': must be true or false \(the follow default is false\)$"),
    ("follow", "arrow_every=1.5", r"^arrow_every=1.5: must be an integer \(the follow default is 4\)$"),
    ("follow", "r_init_mm=[1,2]", r"^r_init_mm=\[1, 2\]: must be a number"),
    ("follow", "r_init_mm=0,2,abc", r"^r_init_mm='abc': must be a number"),  # every value of a sweep
    ("follow", "+experiment=glob(nothing*)", r"the glob matches no option of 'experiment'"),
    ("collect", "sensor=tactip_nope", r"valid options for 'sensor'"),
    ("collect", "sensor=tactip_sm", r"^sensor='tactip_sm' is not an available option; did you mean tactip_sim\? "
                                    r"valid options for 'sensor': .*tactip_flex"),
    ("calibrate", "sensor@reference=tactip_flx", r"did you mean tactip_flex\?"),
    ("follow", "+experiment=object_tap_clovr", r"did you mean object_tap_clover\?"),
    ("follow", "+experimnt=object_tap_clover", r"^\+experimnt: the follow config has no key .*\(did you mean experiment\?\)$"),
    ("follow", "sensr=tactip_sim", r"^sensr: not a key of the follow config \(did you mean sensor\?\)$"),
    ("follow", "object=disk,nope", r"^object='nope' is not an available option; valid options for 'object'"),
    ("follow", "object=disk,clovr", r"^object='clovr' is not an available option; did you mean clover\?"),
    ("follow", "motion=[0,0]", r"^motion=\[0, 0\]: a config group takes an option name; options: slide, slide3d, tap, tap3d$"),
    ("train", "model.conv_channels=8", r"must be a list"),
    ("report", "group_by=abc", r"must be a list"),
    ("evaluate", "r_init_mm=1", r"not a key of the evaluate config"),
    ("follow", "r_init_mm=[1,", r"could not parse the overrides"),
    ("train", "task.targets.1.wrap=maybe", r"^task\.targets\.1\.wrap='maybe': must be true or false "
                                           r"\(the train default is false\)$"),
    ("train", "task.targets.0.column=[1]", r"must be a string \(the train default is 'pose_x'\)$"),
    ("train", "task.targets.2.column=pose_y", r"\(task\.targets is a list of 2: its indices are 0 to 1\)$"),
    ("train", "task.targets.0.colum=pose_y", r"\(did you mean task\.targets\.0\.column\?\)$"),
    ("train", "model.conv_channels.0=abc", r"^model\.conv_channels\.0='abc': must be an integer"),
    ("train", "seed.0=1", r"\(seed is a single value, not a mapping\)$"),
])
def test_bad_overrides_give_one_clear_error_before_the_job_runs(job, override, message):
    with pytest.raises(TouchlabError, match=message):
        check_overrides(job, [override])


@pytest.mark.parametrize(("job", "overrides"), [
    ("follow", ["r_init_mm=-6,0,9", "perception=oracle", "+experiment=glob([table1_*,object_*])", "-m"]),
    ("follow", ["sensor=tactip_331", "sensor.noise_std=2", "video=true", "label=mine", "max_steps=null"]),
    ("train", ["model=cnn_b", "max_epochs=3", "lr=1e-3", "threads=2", "hydra.launcher.n_jobs=1"]),
    ("train", ["task.targets.0.column=pose_y", "task.targets.1.wrap=true", "model.conv_channels.0=4"]),
    ("collect", ["taps=20", "r_range_mm=[-6,9]", "datasets_dir=${paths.outputs}/elsewhere"]),
    ("report", ["experiments=[follow,other]", "parent_run=abc123", "filter=\"params.x = '1'\""]),
])
def test_good_overrides_pass(job, overrides):
    check_overrides(job, overrides)


FOLLOW_KEYS = sorted(k for k, v in CONFIGS["follow"].items() if k != "hydra" and not isinstance(v, dict))
OVERRIDE_VALUES = st.one_of(st.integers(-10**6, 10**6), st.floats(allow_nan=False, allow_infinity=False),
                            st.booleans(), st.text("abcxyz_", min_size=1, max_size=5), st.just("null"),
                            st.lists(st.integers(-5, 5), max_size=3))


@PROPERTY
@given(st.one_of(st.sampled_from(FOLLOW_KEYS), st.text("abcdefghijklmnopqrstuvwxyz_", min_size=1, max_size=8)),
       OVERRIDE_VALUES, st.booleans())
def test_random_overrides_pass_or_give_the_clear_error(key, value, add):
    text = ("[" + ",".join(map(str, value)) + "]") if isinstance(value, list) else str(value).lower()
    try:
        check_overrides("follow", [f"{'+' if add else ''}{key}={text}"])
    except TouchlabError as error:
        assert key in str(error)


def test_an_unknown_job_name_gets_the_closest_one(capsys):
    from touchlab.cli import main

    assert main(["trian", "max_epochs=1"]) == 2
    assert capsys.readouterr().err.strip() == (
        "touchlab: error: unknown job 'trian'; did you mean train? jobs are: show, collect, import, train, evaluate, "
        "follow, reproduce, transfer, report, calibrate, calibrate-real, translate, train-policy, adapt, correct, plugins, "
        "convert-model, ui")


def test_the_up_front_check_covers_job_ranges_and_leaves_plugin_ranges_to_their_class():
    """What the README says is checked before a sweep starts: a job key's range is; a plugin key's range is its class's."""
    from touchlab.plugins import build_kind

    with pytest.raises(TouchlabError, match=r"^max_steps=0: "):
        check_overrides("follow", ["-m", "perception=oracle", "max_steps=5,0"])
    with pytest.raises(TouchlabError, match=r"model.dropout.*\(in the sweep's job with model=pin_bayes\)"):
        check_overrides("train", ["-m", "model=cnn_a,pin_bayes", "model.dropout=0.1"])
    check_overrides("follow", ["-m", "perception=oracle", "policy.gain_r=0.5,5"])
    with pytest.raises(TouchlabError, match=r"gain_r=5 must be in \(0, 2\]"):
        build_kind("policy", compose("follow", ["perception=oracle", "policy.gain_r=5"]).policy)
