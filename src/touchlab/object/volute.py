"""The paper's volute lamina: quarter arcs of growing radius joined tangentially, closed by a step."""
from __future__ import annotations

import math

from touchlab.errors import TouchlabError
from touchlab.object.planar import Line, PathObject, check_positive, check_radii, tangent_arcs


class Volute(PathObject):
    """Arcs of ``radii_mm`` each sweeping ``segment_deg`` CCW, then a straight step back to the start.

    The contour starts at the step's inner (reflex) corner and runs CCW; the step is its last piece.
    """

    rgba = (0.95, 0.7, 0.45, 1.0)

    def __init__(self, radii_mm: list[float] = (30.0, 40.0, 50.0, 60.0), segment_deg: float = 90.0,
                 height_mm: float = 6.0, name: str = "volute") -> None:
        radii = check_radii(name, radii_mm)
        sweep = math.radians(float(segment_deg))
        if not 0 < sweep * len(radii) <= 2 * math.pi + 1e-9:
            raise TouchlabError(
                f"object {name!r}: segment_deg={segment_deg} × {len(radii)} radii must be in (0, 360] degrees"
            )
        arcs = tangent_arcs(radii, sweep)
        step = Line(arcs[-1].point(arcs[-1].end_angle), arcs[0].point(arcs[0].start))
        super().__init__([*arcs, step], check_positive(name, "height_mm", height_mm), name=name)

