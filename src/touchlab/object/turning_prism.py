"""A turning prism: a curved wedge (an annular sector seen from above) whose top climbs as it turns, a
helical ramp z = h + c·φ; its outer edge is an open 3-D edge route (follow_kind = "edge") that climbs
``climb_mm`` while it turns ``sweep_deg``.

On the edge at angle φ the route direction is (−R sin φ, R cos φ, c) normalised, the top's normal
(c sin φ / R, −c cos φ / R, 1) normalised and the edge normal the radial (cos φ, sin φ, 0): all three ⟂.
"""
from __future__ import annotations

import math

import numpy as np

from touchlab.errors import TouchlabError
from touchlab.object.solid import ON_EDGE, ROUTE_SPACING, SolidSurface, check_number
from touchlab.object.surface import Route3D, unit_rows


class TurningPrism(SolidSurface):
    """A sector between ``inner_radius_mm`` and ``outer_radius_mm`` over ``sweep_deg`` (centred on +x about its
    axis), its top ``start_height_mm`` high at the clockwise end and ``climb_mm`` higher at the other; the
    object frame's origin is the middle of its footprint's bounding box (the axis is at ``axis``)."""

    follow_kind = "edge"
    rgba = (0.8, 0.74, 0.88, 1.0)

    def __init__(self, inner_radius_mm: float = 40.0, outer_radius_mm: float = 90.0, sweep_deg: float = 120.0,
                 start_height_mm: float = 15.0, climb_mm: float = 20.0, route_margin_mm: float = 20.0,
                 compliance: float = 0.0, name: str = "turning_prism") -> None:
        self.inner = check_number(name, "inner_radius_mm", inner_radius_mm, 0.0, 2000.0, low_open=True) * 1e-3
        self.outer = check_number(name, "outer_radius_mm", outer_radius_mm, 0.0, 2000.0, low_open=True) * 1e-3
        if self.outer <= self.inner:
            raise TouchlabError(f"object {name!r}: outer_radius_mm={outer_radius_mm} must exceed inner_radius_mm="
                                f"{inner_radius_mm}; raise it")
        self.sweep = math.radians(check_number(name, "sweep_deg", sweep_deg, 0.0, 300.0, low_open=True, unit="deg"))
        self.start = check_number(name, "start_height_mm", start_height_mm, 0.0, 1000.0, low_open=True) * 1e-3
        climb = check_number(name, "climb_mm", climb_mm, -start_height_mm, 1000.0, low_open=True) * 1e-3
        self.rate = climb / self.sweep  # metres of height per radian turned
        margin = check_number(name, "route_margin_mm", route_margin_mm, 0.0, 1000.0) * 1e-3
        self.margin_angle = margin / self.outer
        if 2 * self.margin_angle >= self.sweep:
            raise TouchlabError(f"object {name!r}: route_margin_mm={route_margin_mm} leaves no edge to follow on a "
                                f"{sweep_deg}° sweep; lower it or raise sweep_deg")
        angles = np.linspace(-self.sweep / 2, self.sweep / 2, 721)
        corners = np.concatenate([np.column_stack([np.cos(angles), np.sin(angles)]) * r for r in (self.inner, self.outer)])
        self.axis = -(corners.min(axis=0) + corners.max(axis=0)) / 2  # the axis in the object frame
        super().__init__(name, compliance)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        angles = np.linspace(-self.sweep / 2, self.sweep / 2, 721)
        ring = np.concatenate([np.column_stack([np.cos(angles), np.sin(angles)]) * r for r in (self.inner, self.outer)])
        ring = ring + self.axis
        return (float(ring[:, 0].min()), float(ring[:, 0].max()), float(ring[:, 1].min()), float(ring[:, 1].max()))

    def _polar(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        u = np.asarray(x, dtype=float) - self.axis[0]
        v = np.asarray(y, dtype=float) - self.axis[1]
        u, v = np.broadcast_arrays(u, v)
        return u, v, np.hypot(u, v), np.arctan2(v, u)

    def surface_height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        _, _, r, phi = self._polar(x, y)
        inside = (r >= self.inner - ON_EDGE) & (r <= self.outer + ON_EDGE) & (np.abs(phi) <= self.sweep / 2 + ON_EDGE)
        return np.where(inside, self.start + self.rate * (phi + self.sweep / 2), 0.0)

    def footprint_distance(self, x: np.ndarray, y: np.ndarray) -> np.ndarray | None:
        _, _, r, phi = self._polar(x, y)
        beyond = np.abs(phi) - self.sweep / 2  # angle past the flat ends, as a distance along the arc at r
        ends = np.where(np.abs(beyond) < np.pi / 2, r * np.sin(np.clip(beyond, -np.pi / 2, np.pi / 2)), r)
        return np.maximum.reduce([r - self.outer, self.inner - r, ends])

    def surface_normal(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(c·v/r², −c·u/r², 1) normalised, (u, v) from the axis, c the climb per radian."""
        u, v, r, _ = self._polar(x, y)
        r2 = np.maximum(r, 1e-6) ** 2
        n = np.stack([self.rate * v / r2, -self.rate * u / r2, np.ones_like(u)], axis=-1)
        return n / np.linalg.norm(n, axis=-1, keepdims=True)

    def build_route(self) -> Route3D:
        first, last = -self.sweep / 2 + self.margin_angle, self.sweep / 2 - self.margin_angle
        count = max(2, math.ceil((last - first) * math.hypot(self.outer, self.rate) / ROUTE_SPACING) + 1)
        phi = np.linspace(first, last, count)
        radial = np.column_stack([np.cos(phi), np.sin(phi), np.zeros(count)])
        points = self.outer * radial + (self.axis[0], self.axis[1], 0.0)
        points[:, 2] = self.start + self.rate * (phi + self.sweep / 2)
        along = np.column_stack([-self.outer * np.sin(phi), self.outer * np.cos(phi), np.full(count, self.rate)])
        return Route3D(points, unit_rows(along), self.surface_normal(points[:, 0], points[:, 1]),
                       edge_normals=radial)
