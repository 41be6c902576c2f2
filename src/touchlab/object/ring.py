"""A ring (a mug's rim): a hollow cylinder whose flat rim is followed along its outer edge, a closed 3-D
edge route (follow_kind = "edge"), counter-clockwise from 12 o'clock.

Along it the top's normal is up and the edge normal points radially out, off the rim.
"""
from __future__ import annotations

import math

import numpy as np

from touchlab.errors import TouchlabError
from touchlab.object.solid import ON_EDGE, ROUTE_SPACING, SolidSurface, check_number
from touchlab.object.surface import Route3D


class Ring(SolidSurface):
    """A tube ``outer_diameter_mm`` across with a ``wall_mm`` wall, ``height_mm`` tall, open at the top."""

    follow_kind = "edge"
    rgba = (0.9, 0.9, 0.86, 1.0)

    def __init__(self, outer_diameter_mm: float = 90.0, wall_mm: float = 8.0, height_mm: float = 60.0,
                 compliance: float = 0.0, name: str = "ring") -> None:
        self.outer = check_number(name, "outer_diameter_mm", outer_diameter_mm, 0.0, 2000.0, low_open=True) / 2e3
        wall = check_number(name, "wall_mm", wall_mm, 0.0, 1000.0, low_open=True) * 1e-3
        if wall >= self.outer:
            raise TouchlabError(f"object {name!r}: wall_mm={wall_mm} fills the ring; keep it below half of "
                                f"outer_diameter_mm={outer_diameter_mm}")
        self.inner = self.outer - wall
        self.rim_height = check_number(name, "height_mm", height_mm, 0.0, 1000.0, low_open=True) * 1e-3
        super().__init__(name, compliance)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        r = self.outer
        return (-r, r, -r, r)

    def surface_height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        r = np.hypot(x, y)
        return np.where((r >= self.inner - ON_EDGE) & (r <= self.outer + ON_EDGE), self.rim_height, 0.0)

    def footprint_distance(self, x: np.ndarray, y: np.ndarray) -> np.ndarray | None:
        r = np.hypot(x, y)
        return np.maximum(r - self.outer, self.inner - r)

    def surface_normal(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        shape = np.broadcast(np.asarray(x), np.asarray(y)).shape
        return np.broadcast_to(np.array([0.0, 0.0, 1.0]), (*shape, 3)).copy()

    def build_route(self) -> Route3D:
        count = math.ceil(2 * math.pi * self.outer / ROUTE_SPACING)
        angle = math.pi / 2 + 2 * math.pi * np.arange(count) / count
        radial = np.column_stack([np.cos(angle), np.sin(angle), np.zeros(count)])
        points = self.outer * radial + (0.0, 0.0, self.rim_height)
        along = np.column_stack([-radial[:, 1], radial[:, 0], np.zeros(count)])
        return Route3D(points, along, self.surface_normal(points[:, 0], points[:, 1]), closed=True,
                       edge_normals=radial)
