"""The skin's drape past an object's edge: exponential fall-off from the nearest contact, none at ℓ = 0."""
import math

import numpy as np
import pytest

from touchlab.sensor.membrane import Drape

CELL = 0.5e-3


def test_past_a_cliff_the_skin_falls_off_exponentially_from_the_edge_depth():
    """A flat press whose contact ends at x = 20 cells: beyond it w = depth·exp(−d/ℓ), d from the edge."""
    length, depth, size = 1.5e-3, 2e-3, 60
    inside = np.ones((size, size), dtype=bool)
    h = np.zeros((size, size), dtype=np.float32)
    h[:, :21] = depth
    w = Drape(inside, CELL, length)(h[inside]).reshape(size, size)
    row = w[30]
    np.testing.assert_allclose(row[:21], depth)  # the skin sits on the object
    for k in (1, 4, 10):
        assert row[20 + k] == pytest.approx(depth * math.exp(-k * CELL / length), rel=1e-5)
    assert np.all(np.diff(row[20:]) < 0)  # falls off monotonically past the edge


def test_the_drape_starts_from_the_depth_where_the_skin_leaves_the_object():
    """A diagonal distance uses OpenCV's 5x5 mask (1.4 per diagonal step); each sample drapes from its nearest contact."""
    length = 2e-3
    inside = np.ones((41, 41), dtype=bool)
    h = np.zeros((41, 41), dtype=np.float32)
    h[20, 20] = 1e-3
    h[20, 10] = 3e-4
    w = Drape(inside, CELL, length)(h[inside]).reshape(41, 41)
    assert w[23, 23] == pytest.approx(1e-3 * math.exp(-3 * 1.4 * CELL / length), rel=1e-4)
    assert w[20, 8] == pytest.approx(3e-4 * math.exp(-2 * CELL / length), rel=1e-5)  # nearer the shallow one


def test_the_drape_never_lowers_the_skin_and_is_off_at_zero_length():
    rng = np.random.default_rng(3)
    inside = np.ones((30, 30), dtype=bool)
    inside[:3] = False
    h = np.maximum(rng.normal(size=int(inside.sum())).astype(np.float32), 0) * 1e-3
    assert np.all(Drape(inside, CELL, 2e-3)(h) >= h)
    assert Drape(inside, CELL, 0.0)(h) is h
    assert Drape(inside, CELL, 2e-3)(np.zeros_like(h)).max() == 0.0
