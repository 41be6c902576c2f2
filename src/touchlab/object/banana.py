"""The YCB plastic banana: a curved, tapering outline whose top height varies, with weak ridges."""
from __future__ import annotations

import math

import numpy as np
from shapely import affinity
from shapely.geometry import Polygon

from touchlab.errors import TouchlabError
from touchlab.object.planar import PlanarObject, check_positive

BEND_RADIUS = 0.13  # metres: radius of the arc the banana's centre line follows
STEM_PHASE = 0.06  # where along the sin() width profile the blunt stem is cut (0 would be a point)


class Banana(PlanarObject):
    """A crescent ``length_mm`` along its curved centre line, up to ``width_mm`` wide, stem on −x, tip on +x.

    The tip tapers to a rounded point and sags, so its edge is ill-defined. The top height is
    ``height_mm`` on average and varies by about ``height_variation_mm`` along the length, with weak
    longitudinal ridges (``top_height``). The MuJoCo geometry is an extruded mesh at the mean height.
    """

    rgba = (0.98, 0.85, 0.25, 1.0)

    def __init__(self, length_mm: float = 190.0, width_mm: float = 36.0, height_mm: float = 35.0,
                 height_variation_mm: float = 4.0, name: str = "banana") -> None:
        self.length = check_positive(name, "length_mm", length_mm)
        self.width = check_positive(name, "width_mm", width_mm)
        height = check_positive(name, "height_mm", height_mm)
        self.variation = float(height_variation_mm) * 1e-3
        if not math.isfinite(self.variation) or not 0 <= self.variation < height:
            raise TouchlabError(
                f"object {name!r}: height_variation_mm={height_variation_mm} must be ≥ 0 and below height_mm"
            )
        self.span = self.length / BEND_RADIUS
        s = np.linspace(0.0, 1.0, 600)
        hw = self.half_width(s)
        angle = self._angle(s)
        outer = np.column_stack([np.cos(angle), np.sin(angle)]) * (BEND_RADIUS + hw)[:, None]
        inner = np.column_stack([np.cos(angle), np.sin(angle)]) * (BEND_RADIUS - hw)[:, None]
        raw = Polygon(np.vstack([inner, outer[::-1][1:]]) + (0.0, BEND_RADIUS)).simplify(2e-6)
        lo, hi = np.asarray(raw.bounds[:2]), np.asarray(raw.bounds[2:])
        self.offset = (lo + hi) / 2
        super().__init__(affinity.translate(raw, *(-self.offset)), height, name=name)
        self._mean_shape = 0.0
        xs, ys = np.meshgrid(np.arange(lo[0], hi[0], 1e-3), np.arange(lo[1], hi[1], 1e-3))
        xs, ys = xs - self.offset[0], ys - self.offset[1]
        inside = self.contains(xs, ys)
        self._mean_shape = float(self._shape(xs[inside], ys[inside]).mean())

    def half_width(self, s: np.ndarray) -> np.ndarray:
        """Half the width at fraction ``s`` of the length (0 = stem, 1 = tip)."""
        phase = STEM_PHASE + (1 - STEM_PHASE) * np.asarray(s)
        return self.width / 2 * np.sin(np.pi * np.clip(phase, 0.0, 1.0)) ** 0.6

    def _angle(self, s: np.ndarray) -> np.ndarray:
        return -np.pi / 2 - self.span / 2 + self.span * np.asarray(s)

    def _shape(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Dimensionless height shape: high mid-length, a sagging tip, three weak longitudinal ridges."""
        px, py = x + self.offset[0], y + self.offset[1] - BEND_RADIUS
        s = np.clip((np.arctan2(py, px) + np.pi / 2 + self.span / 2) / self.span, 0.0, 1.0)
        t = np.clip((np.hypot(px, py) - BEND_RADIUS) / np.maximum(self.half_width(s), 1e-4), -1.0, 1.0)
        sag = np.clip((s - 0.8) / 0.2, 0.0, 1.0)
        return 0.6 * np.sin(np.pi * s) - 0.4 * sag * sag * (3 - 2 * sag) + 0.15 * np.abs(np.cos(1.5 * np.pi * t))

    def top_height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Mean height plus the variation; its area mean over the outline is ``height`` (= ``surface_z()``)."""
        return self.height + self.variation * (self._shape(x, y) - self._mean_shape)
