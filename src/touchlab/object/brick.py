"""The YCB foam brick: a compliant rounded rectangle."""
from __future__ import annotations

import math

from touchlab.errors import TouchlabError
from touchlab.object.planar import Arc, Line, PathObject, check_positive


class Brick(PathObject):
    """``width_mm`` (x) × ``length_mm`` (y) with ``corner_radius_mm`` corners; contour starts mid top edge, CCW."""

    rgba = (0.95, 0.45, 0.35, 1.0)

    def __init__(self, width_mm: float = 50.0, length_mm: float = 75.0, corner_radius_mm: float = 3.0,
                 height_mm: float = 50.0, compliance: float = 0.5, name: str = "brick") -> None:
        w = check_positive(name, "width_mm", width_mm) / 2
        h = check_positive(name, "length_mm", length_mm) / 2
        r = float(corner_radius_mm) * 1e-3
        if not math.isfinite(r) or r < 0 or r >= min(w, h):
            raise TouchlabError(
                f"object {name!r}: corner_radius_mm={corner_radius_mm} must be ≥ 0 and below half the "
                f"smaller side ({min(w, h) * 1e3:g} mm)"
            )
        quarter = math.pi / 2
        pieces = [
            Line((0.0, h), (-w + r, h)), Arc((-w + r, h - r), r, quarter, quarter),
            Line((-w, h - r), (-w, -h + r)), Arc((-w + r, -h + r), r, 2 * quarter, quarter),
            Line((-w + r, -h), (w - r, -h)), Arc((w - r, -h + r), r, 3 * quarter, quarter),
            Line((w, -h + r), (w, h - r)), Arc((w - r, h - r), r, 0.0, quarter),
            Line((w - r, h), (0.0, h)),
        ]
        super().__init__(pieces, check_positive(name, "height_mm", height_mm), name=name, compliance=compliance)
