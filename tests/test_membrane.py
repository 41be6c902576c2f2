"""The skin's drape past an object's edge: exact exponential decay on the chamfer grid, none at ℓ = 0."""
import math

import numpy as np
import pytest

from touchlab.sensor.membrane import Drape

CELL = 0.5e-3


def point_contact(length: float, size: int = 41, depth: float = 1e-3) -> tuple[np.ndarray, Drape]:
    inside = np.ones((size, size), dtype=bool)
    h = np.zeros((size, size), dtype=np.float32)
    h[size // 2, size // 2] = depth
    drape = Drape(inside, CELL, length)
    return drape(h[inside]).reshape(size, size), drape


def test_a_point_contact_drapes_with_exponential_decay_along_sides_and_diagonals():
    length = 1.5e-3
    w, drape = point_contact(length)
    c = 20
    assert w[c, c] == pytest.approx(1e-3)  # the skin sits on the contact
    for k in (1, 3, 6):
        assert w[c, c + k] == pytest.approx(1e-3 * math.exp(-k * CELL / length), rel=1e-5)
        assert w[c - k, c] == pytest.approx(1e-3 * math.exp(-k * CELL / length), rel=1e-5)
        assert w[c + k, c + k] == pytest.approx(1e-3 * math.exp(-k * math.sqrt(2) * CELL / length), rel=1e-5)
    # a knight's move: one side step and one diagonal step (the 3x3 chamfer distance 1 + sqrt 2)
    assert w[c + 1, c + 2] == pytest.approx(1e-3 * math.exp(-(1 + math.sqrt(2)) * CELL / length), rel=1e-5)
    reach = drape.steps
    assert reach == math.ceil(5 * length / CELL)
    assert w[c, c + reach + 1] == 0.0  # nothing beyond the reach (exp(-5) of the depth)


def test_the_drape_never_lowers_the_skin_and_is_off_at_zero_length():
    rng = np.random.default_rng(3)
    inside = np.ones((30, 30), dtype=bool)
    inside[:3] = False
    h = np.maximum(rng.normal(size=int(inside.sum())).astype(np.float32), 0) * 1e-3
    assert np.all(Drape(inside, CELL, 2e-3)(h) >= h)
    assert Drape(inside, CELL, 0.0)(h) is h
    assert Drape(inside, CELL, 2e-3)(np.zeros_like(h)).max() == 0.0
