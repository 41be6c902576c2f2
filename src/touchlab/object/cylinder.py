"""A cylinder lying on the table along x: its side is a top curved one way, the route goes round it across
the top (at x = 0), from where the side tilts ``route_tilt_deg`` one way to where it tilts as far the other.
"""
from __future__ import annotations

import math

import numpy as np

from touchlab.object.solid import SolidSurface, check_number
from touchlab.object.surface import Route3D


class Cylinder(SolidSurface):
    """A cylinder of ``radius_mm`` and ``length_mm`` resting on the table, its axis at (y, z) = (0, R)."""

    rgba = (0.74, 0.84, 0.78, 1.0)

    def __init__(self, radius_mm: float = 40.0, length_mm: float = 150.0, route_tilt_deg: float = 50.0,
                 compliance: float = 0.0, name: str = "cylinder") -> None:
        self.radius = check_number(name, "radius_mm", radius_mm, 5.0, 1000.0) * 1e-3
        self.length = check_number(name, "length_mm", length_mm, 0.0, 2000.0, low_open=True) * 1e-3
        self.route_tilt = math.radians(check_number(name, "route_tilt_deg", route_tilt_deg, 0.0, 80.0,
                                                    low_open=True, unit="deg"))
        super().__init__(name, compliance)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        return (-self.length / 2, self.length / 2, -self.radius, self.radius)

    def surface_height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        side = self.radius + np.sqrt(np.maximum(self.radius**2 - y**2, 0.0))
        return np.where((np.abs(x) <= self.length / 2) & (np.abs(y) <= self.radius), side, 0.0)

    def footprint_distance(self, x: np.ndarray, y: np.ndarray) -> np.ndarray | None:
        return np.abs(x) - self.length / 2  # the side meets the table by itself; the flat ends are walls

    def surface_normal(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(0, y, z − R) / R: radial from the axis."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        y = np.clip(y, -self.radius, self.radius)
        return np.stack([np.zeros_like(x), y, np.sqrt(self.radius**2 - y**2)], axis=-1) / self.radius

    def build_route(self) -> Route3D:
        reach = self.radius * math.sin(self.route_tilt)
        return self.line_route((0.0, -reach), (0.0, reach))
