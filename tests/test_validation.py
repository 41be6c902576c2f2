"""Property-based checks: bad config values and bad object outlines always give one clear TouchlabError."""
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from omegaconf import OmegaConf
from shapely.geometry import Polygon

from touchlab.config import compose
from touchlab.errors import TouchlabError
from touchlab.jobs import collect, follow, train
from touchlab.object.planar import PlanarObject
from touchlab.validate import check_number, check_range

VALIDATORS = {"collect": collect.validate, "train": train.validate, "follow": follow.validate}
CONFIGS = {job: compose(job, ["perception=oracle"] if job == "follow" else []) for job in VALIDATORS}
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
    ("follow", "frames_kept"): (1, None, True, False, False),
    ("follow", "slide_frames_used"): (1, None, True, False, False),
    ("follow", "end_tolerance_mm"): (0, None, False, True, False),
    ("follow", "policy.step_mm"): (0, None, False, True, False),
    ("follow", "arrow_every"): (1, None, True, False, False),
}
OPTIONAL = {("train", "shift_augmentation"): (0, 0.5, False, False, True),
            ("train", "threads"): (1, None, True, False, False),
            ("follow", "max_steps"): (1, None, True, False, False),
            ("follow", "threads"): (1, None, True, False, False)}
RANGES = [("collect", "r_range_mm"), ("collect", "theta_range_deg")]

NOT_A_NUMBER = st.one_of(st.text(max_size=6), st.booleans(), st.just(math.nan), st.just(math.inf),
                         st.just(-math.inf), st.lists(st.integers(), max_size=3))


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


def configured(job: str, key: str, value: object):
    cfg = CONFIGS[job].copy()
    OmegaConf.update(cfg, key, value, merge=False)
    return cfg


def test_the_default_configs_pass():
    for job, validate in VALIDATORS.items():
        validate(CONFIGS[job])


@PROPERTY
@given(st.data())
def test_a_bad_config_value_gives_one_clear_error_naming_the_key(data):
    job, key, values = data.draw(st.sampled_from(BAD), label="key")
    value = data.draw(values, label="value")
    with pytest.raises(TouchlabError) as error:
        VALIDATORS[job](configured(job, key, value))
    assert f"{key.split('.')[-1]}" in str(error.value)
    assert "must" in str(error.value)


def test_errors_name_the_value_and_the_allowed_range():
    with pytest.raises(TouchlabError, match=r"^lr=0: must be a number > 0$"):
        train.validate(configured("train", "lr", 0))
    with pytest.raises(TouchlabError, match=r"^val_fraction=1.5: must be a number in \(0, 1\)$"):
        train.validate(configured("train", "val_fraction", 1.5))
    with pytest.raises(TouchlabError, match=r"^taps=-3: must be an integer ≥ 1$"):
        collect.validate(configured("collect", "taps", -3))
    with pytest.raises(TouchlabError, match=r"^policy.step_mm=0: must be a number > 0$"):
        follow.validate(configured("follow", "policy.step_mm", 0))
    assert check_number("k", 3, 1, 5, integer=True) == 3 and check_range("k", [1, 2]) == (1.0, 2.0)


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
