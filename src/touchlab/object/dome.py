"""A dome: a spherical cap on a round plinth, the simplest curved top to follow (its normal is radial).

The top is the sphere of radius ``sphere_radius_mm`` cut ``cap_height_mm`` below its top, standing on a
cylinder ``base_height_mm`` tall; the route crosses the apex along x, from where the surface tilts
``route_tilt_deg`` one way to where it tilts as far the other.
"""
from __future__ import annotations

import math

import numpy as np

from touchlab.errors import TouchlabError
from touchlab.object.solid import SolidSurface, check_number
from touchlab.object.surface import Route3D


class Dome(SolidSurface):
    """A spherical cap of sphere radius R and height h on a plinth; centre of the sphere at (0, 0, z_c)."""

    rgba = (0.78, 0.84, 0.92, 1.0)

    def __init__(self, sphere_radius_mm: float = 80.0, cap_height_mm: float = 30.0, base_height_mm: float = 10.0,
                 route_tilt_deg: float = 35.0, compliance: float = 0.0, name: str = "dome") -> None:
        self.radius = check_number(name, "sphere_radius_mm", sphere_radius_mm, 5.0, 2000.0) * 1e-3
        cap = check_number(name, "cap_height_mm", cap_height_mm, 0.0, 1000.0, low_open=True) * 1e-3
        if cap > self.radius:
            raise TouchlabError(f"object {name!r}: cap_height_mm={cap_height_mm} exceeds sphere_radius_mm="
                                f"{sphere_radius_mm}; a dome is at most a hemisphere, lower cap_height_mm")
        self.base = check_number(name, "base_height_mm", base_height_mm, 0.0, 1000.0) * 1e-3
        self.centre_z = self.base + cap - self.radius
        self.rim_radius = math.sqrt(cap * (2 * self.radius - cap))
        rim_tilt = math.degrees(math.asin(self.rim_radius / self.radius))
        tilt = check_number(name, "route_tilt_deg", route_tilt_deg, 0.0, 89.0, low_open=True, unit="deg")
        if tilt > rim_tilt:
            raise TouchlabError(f"object {name!r}: route_tilt_deg={route_tilt_deg} is steeper than the dome's rim "
                                f"({rim_tilt:.1f}°); lower it or raise cap_height_mm")
        self.route_tilt = math.radians(tilt)
        super().__init__(name, compliance)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        r = self.rim_radius
        return (-r, r, -r, r)

    @property
    def centre(self) -> np.ndarray:
        """The sphere's centre (m, object frame)."""
        return np.array([0.0, 0.0, self.centre_z])

    def surface_height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        rho2 = np.asarray(x, dtype=float) ** 2 + np.asarray(y, dtype=float) ** 2
        cap = self.centre_z + np.sqrt(np.maximum(self.radius**2 - rho2, 0.0))
        return np.where(rho2 <= self.rim_radius**2, cap, 0.0)

    def footprint_distance(self, x: np.ndarray, y: np.ndarray) -> np.ndarray | None:
        return np.hypot(x, y) - self.rim_radius

    def surface_normal(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(p − centre) / R on the cap; straight up on the plinth's rim and the table."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        on_cap = x**2 + y**2 <= self.rim_radius**2
        z = self.surface_height(x, y) - self.centre_z
        normal = np.stack([x, y, z], axis=-1) / self.radius
        normal[~on_cap] = (0.0, 0.0, 1.0)
        return normal

    def build_route(self) -> Route3D:
        reach = self.radius * math.sin(self.route_tilt)
        return self.line_route((-reach, 0.0), (reach, 0.0))
