"""Three laminae built from shapely outlines (sizes in mm in the constructors, metres inside)."""
from __future__ import annotations

import math

import numpy as np
from shapely.affinity import scale
from shapely.geometry import Point, Polygon, box

from touchlab.errors import TouchlabError
from touchlab.object.planar import PlanarObject

MM = 1e-3


def _positive(name: str, **values: float) -> None:
    for key, value in values.items():
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise TouchlabError(f"{name}: {key}={value!r} must be a positive number of mm")


class ConcaveStar(PlanarObject):
    """A ``points``-point star: tips at ``outer_radius_mm`` rounded to ``tip_radius_mm``, sharp concave
    corners at ``inner_radius_mm``."""

    rgba = (0.95, 0.75, 0.3, 1.0)

    def __init__(self, points: int = 5, outer_radius_mm: float = 45.0, inner_radius_mm: float = 25.0,
                 tip_radius_mm: float = 4.0, height_mm: float = 10.0, name: str = "star_concave") -> None:
        _positive(name, outer_radius_mm=outer_radius_mm, inner_radius_mm=inner_radius_mm,
                  tip_radius_mm=tip_radius_mm, height_mm=height_mm)
        if int(points) < 3 or not inner_radius_mm < outer_radius_mm:
            raise TouchlabError(f"{name}: needs points >= 3 (got {points!r}) and inner_radius_mm < outer_radius_mm "
                                f"(got {inner_radius_mm!r} >= {outer_radius_mm!r})")
        k = np.arange(2 * int(points))
        radius = np.where(k % 2 == 0, outer_radius_mm, inner_radius_mm) * MM
        angle = math.pi / 2 + k * math.pi / int(points)
        star = Polygon(np.column_stack([radius * np.cos(angle), radius * np.sin(angle)]))
        # opening (erode, then dilate) rounds the convex tips and leaves the concave corners sharp
        rounded = star.buffer(-tip_radius_mm * MM, join_style="mitre").buffer(tip_radius_mm * MM, quad_segs=32)
        super().__init__(rounded, height=height_mm * MM, name=name)


class NotchedRectangle(PlanarObject):
    """A ``width_mm`` × ``length_mm`` rectangle with corners rounded to ``corner_radius_mm`` and a
    ``notch_width_mm`` × ``notch_depth_mm`` rectangular notch in the middle of its right side."""

    rgba = (0.6, 0.8, 0.55, 1.0)

    def __init__(self, width_mm: float = 90.0, length_mm: float = 60.0, corner_radius_mm: float = 8.0,
                 notch_width_mm: float = 16.0, notch_depth_mm: float = 10.0, height_mm: float = 10.0,
                 name: str = "notched_rectangle") -> None:
        _positive(name, width_mm=width_mm, length_mm=length_mm, corner_radius_mm=corner_radius_mm,
                  notch_width_mm=notch_width_mm, notch_depth_mm=notch_depth_mm, height_mm=height_mm)
        if not (2 * corner_radius_mm < min(width_mm, length_mm) and notch_width_mm < length_mm - 2 * corner_radius_mm
                and notch_depth_mm < width_mm / 2):
            raise TouchlabError(f"{name}: the corners (radius {corner_radius_mm} mm) and the notch "
                                f"({notch_width_mm} x {notch_depth_mm} mm) must fit the {width_mm} x {length_mm} mm "
                                "rectangle")
        hx, hy, r = width_mm / 2 * MM, length_mm / 2 * MM, corner_radius_mm * MM
        body = box(-hx + r, -hy + r, hx - r, hy - r).buffer(r, quad_segs=32)
        notch = box(hx - notch_depth_mm * MM, -notch_width_mm / 2 * MM, hx + MM, notch_width_mm / 2 * MM)
        super().__init__(body.difference(notch), height=height_mm * MM, name=name)


class Ellipse(PlanarObject):
    """An ellipse with semi-axes ``semi_x_mm`` and ``semi_y_mm``."""

    rgba = (0.7, 0.65, 0.9, 1.0)

    def __init__(self, semi_x_mm: float = 60.0, semi_y_mm: float = 35.0, height_mm: float = 10.0,
                 name: str = "ellipse") -> None:
        _positive(name, semi_x_mm=semi_x_mm, semi_y_mm=semi_y_mm, height_mm=height_mm)
        outline = scale(Point(0.0, 0.0).buffer(1.0, quad_segs=128), semi_x_mm * MM, semi_y_mm * MM)
        super().__init__(outline, height=height_mm * MM, name=name)
