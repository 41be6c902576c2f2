"""A saddle: a square block whose top is the hyperbolic paraboloid z = h + (x² − y²) / (2ρ), curving up
along x and down along y, so the sensor's tilt changes both ways at once along a diagonal route.
"""
from __future__ import annotations

import math

import numpy as np

from touchlab.errors import TouchlabError
from touchlab.object.solid import SolidSurface, check_number
from touchlab.object.surface import Route3D


class Saddle(SolidSurface):
    """A ``size_mm`` square whose top is ``height_mm`` high at the centre with principal curvature radii ±ρ."""

    rgba = (0.86, 0.76, 0.7, 1.0)

    def __init__(self, size_mm: float = 140.0, height_mm: float = 40.0, curvature_radius_mm: float = 120.0,
                 route_angle_deg: float = 30.0, route_margin_mm: float = 25.0, compliance: float = 0.0,
                 name: str = "saddle") -> None:
        self.half = check_number(name, "size_mm", size_mm, 0.0, 2000.0, low_open=True) * 1e-3 / 2
        self.mid_height = check_number(name, "height_mm", height_mm, 0.0, 1000.0, low_open=True) * 1e-3
        self.rho = check_number(name, "curvature_radius_mm", curvature_radius_mm, 0.0, 1e5, low_open=True) * 1e-3
        drop = self.half**2 / (2 * self.rho)
        if drop >= self.mid_height:
            raise TouchlabError(f"object {name!r}: curvature_radius_mm={curvature_radius_mm} takes the top below the "
                                f"table at the square's sides; raise height_mm above {drop * 1e3:.1f} or the radius")
        self.route_angle = math.radians(check_number(name, "route_angle_deg", route_angle_deg, -180.0, 180.0,
                                                     unit="deg"))
        self.margin = check_number(name, "route_margin_mm", route_margin_mm, 0.0, size_mm / 2, unit="mm") * 1e-3
        if self.margin >= self.half:
            raise TouchlabError(f"object {name!r}: route_margin_mm={route_margin_mm} leaves no route on "
                                f"size_mm={size_mm}; lower it below {size_mm / 2:g}")
        super().__init__(name, compliance)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        return (-self.half, self.half, -self.half, self.half)

    def surface_height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        top = self.mid_height + (x**2 - y**2) / (2 * self.rho)
        return np.where((np.abs(x) <= self.half) & (np.abs(y) <= self.half), top, 0.0)

    def footprint_distance(self, x: np.ndarray, y: np.ndarray) -> np.ndarray | None:
        return np.maximum(np.abs(x), np.abs(y)) - self.half

    def surface_normal(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(−x/ρ, y/ρ, 1), normalised."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        n = np.stack([-x / self.rho, y / self.rho, np.ones_like(x)], axis=-1)
        return n / np.linalg.norm(n, axis=-1, keepdims=True)

    def build_route(self) -> Route3D:
        c, s = math.cos(self.route_angle), math.sin(self.route_angle)
        reach = (self.half - self.margin) / max(abs(c), abs(s))
        return self.line_route((-reach * c, -reach * s), (reach * c, reach * s))
