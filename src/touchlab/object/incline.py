"""An inclined flat: a rectangular block whose flat top rises at ``slope_deg`` along x (0: a level flat).

The plainest surface for a 3-D follow and for checking tilted-sensor images: its normal is the same
everywhere, (−sin α, 0, cos α). The route climbs the top along its centre line, ``route_margin_mm`` in
from each end so the pad stays on the top.
"""
from __future__ import annotations

import math

import numpy as np

from touchlab.errors import TouchlabError
from touchlab.object.solid import SolidSurface, check_number
from touchlab.object.surface import Route3D


class Incline(SolidSurface):
    """A ``length_mm`` × ``width_mm`` block whose top is ``height_mm`` high at its centre, tilted ``slope_deg``."""

    rgba = (0.82, 0.8, 0.74, 1.0)

    def __init__(self, length_mm: float = 160.0, width_mm: float = 100.0, height_mm: float = 40.0,
                 slope_deg: float = 20.0, route_margin_mm: float = 25.0, compliance: float = 0.0,
                 name: str = "incline") -> None:
        self.length = check_number(name, "length_mm", length_mm, 0.0, 2000.0, low_open=True) * 1e-3
        self.width = check_number(name, "width_mm", width_mm, 0.0, 2000.0, low_open=True) * 1e-3
        self.mid_height = check_number(name, "height_mm", height_mm, 0.0, 1000.0, low_open=True) * 1e-3
        self.slope = math.radians(check_number(name, "slope_deg", slope_deg, -60.0, 60.0, unit="deg"))
        drop = math.tan(abs(self.slope)) * self.length / 2
        if drop >= self.mid_height:
            raise TouchlabError(f"object {name!r}: slope_deg={slope_deg} takes the top below the table over "
                                f"length_mm={length_mm}; raise height_mm above {drop * 1e3:.1f} or lower the slope")
        self.margin = check_number(name, "route_margin_mm", route_margin_mm, 0.0, length_mm / 2, low_open=False) * 1e-3
        if 2 * self.margin >= self.length:
            raise TouchlabError(f"object {name!r}: route_margin_mm={route_margin_mm} leaves no route on "
                                f"length_mm={length_mm}; lower it below {length_mm / 2:g}")
        super().__init__(name, compliance)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        return (-self.length / 2, self.length / 2, -self.width / 2, self.width / 2)

    @property
    def unit_normal(self) -> np.ndarray:
        """The top's outward normal (the same everywhere)."""
        return np.array([-math.sin(self.slope), 0.0, math.cos(self.slope)])

    def surface_height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        top = self.mid_height + math.tan(self.slope) * x
        inside = (np.abs(x) <= self.length / 2) & (np.abs(y) <= self.width / 2)
        return np.where(inside, top, 0.0)

    def footprint_distance(self, x: np.ndarray, y: np.ndarray) -> np.ndarray | None:
        return np.maximum(np.abs(x) - self.length / 2, np.abs(y) - self.width / 2)

    def surface_normal(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        shape = np.broadcast(np.asarray(x), np.asarray(y)).shape
        return np.broadcast_to(self.unit_normal, (*shape, 3)).copy()

    def build_route(self) -> Route3D:
        end = self.length / 2 - self.margin
        return self.line_route((-end, 0.0), (end, 0.0))
