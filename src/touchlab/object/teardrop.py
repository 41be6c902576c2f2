"""The paper's "foil": a circle with a sharp tip where two tangent lines meet."""
from __future__ import annotations

import math

from touchlab.errors import TouchlabError
from touchlab.object.planar import Arc, Line, PathObject, check_positive


class Teardrop(PathObject):
    """A circle of ``radius_mm`` plus a tip on +x at ``tip_distance_mm`` from its centre; contour starts at the tip."""

    rgba = (0.55, 0.75, 0.95, 1.0)

    def __init__(self, radius_mm: float = 40.0, tip_distance_mm: float = 90.0, height_mm: float = 10.0,
                 name: str = "teardrop") -> None:
        radius = check_positive(name, "radius_mm", radius_mm)
        tip = check_positive(name, "tip_distance_mm", tip_distance_mm)
        if tip <= radius * 1.001:
            raise TouchlabError(
                f"object {name!r}: tip_distance_mm={tip_distance_mm} must exceed radius_mm={radius_mm} "
                "so the tip lies outside the circle"
            )
        half = math.acos(radius / tip)  # angle of each tangent point from the tip direction
        circle = Arc((0.0, 0.0), radius, half, 2 * math.pi - 2 * half)
        pieces = [Line((tip, 0.0), circle.point(half)), circle, Line(circle.point(-half), (tip, 0.0))]
        super().__init__(pieces, check_positive(name, "height_mm", height_mm), name=name)
