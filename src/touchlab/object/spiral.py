"""The paper's spiral: a narrow ridge along a volute centre line, followed along its outer side (open contour)."""
from __future__ import annotations

import math

import numpy as np
from shapely import affinity
from shapely.geometry import LineString

from touchlab.contour import Contour
from touchlab.errors import TouchlabError
from touchlab.object.planar import (
    CONTOUR_SPACING,
    Arc,
    PlanarObject,
    check_positive,
    check_radii,
    sample_path,
    tangent_arcs,
)


class Spiral(PlanarObject):
    """A ``ridge_width_mm`` ridge on half-circle arcs of ``radii_mm`` joined tangentially (flat end caps).

    The contour is open: the ridge's outer side from the inner end to the outer end, running CCW, with
    normals pointing away from the ridge.
    """

    rgba = (0.8, 0.6, 0.9, 1.0)

    def __init__(self, radii_mm: list[float] = (20.0, 30.0, 40.0, 50.0, 60.0), segment_deg: float = 180.0,
                 ridge_width_mm: float = 5.0, height_mm: float = 6.0, name: str = "spiral") -> None:
        radii = check_radii(name, radii_mm)
        half_width = check_positive(name, "ridge_width_mm", ridge_width_mm) / 2
        if radii[0] <= half_width:
            raise TouchlabError(
                f"object {name!r}: the first radius {radii[0] * 1e3:g} mm must exceed half the ridge width"
            )
        sweep = math.radians(float(segment_deg))
        if not 0 < sweep <= 2 * math.pi:
            raise TouchlabError(f"object {name!r}: segment_deg={segment_deg} must be in (0, 360]")
        centre_line = tangent_arcs(radii, sweep)
        line = sample_path(centre_line, 5e-4, closed=False)
        outline = LineString(line).buffer(half_width, quad_segs=64, cap_style="flat").simplify(2e-6)
        lo, hi = np.asarray(outline.bounds[:2]), np.asarray(outline.bounds[2:])
        self.offset = (lo + hi) / 2
        self.centre_line = line - self.offset
        outer = [Arc(a.centre, a.radius + half_width, a.start, a.sweep) for a in centre_line]
        self._outer = sample_path(outer, CONTOUR_SPACING, closed=False) - self.offset
        super().__init__(affinity.translate(outline, *(-self.offset)), check_positive(name, "height_mm", height_mm), name=name)

    def build_contour(self) -> Contour:
        return Contour.from_polyline(self._outer, closed=False)

