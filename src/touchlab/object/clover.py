"""Four overlapping circular lobes: an outline with reflex corners where neighbouring lobes meet."""
from __future__ import annotations

from shapely.geometry import Point, Polygon
from shapely.ops import unary_union

from touchlab.errors import TouchlabError
from touchlab.object.planar import PlanarObject, check_positive


class Clover(PlanarObject):
    """The union of four circles of ``lobe_radius_mm`` centred ``lobe_offset_mm`` out on ±x and ±y."""

    rgba = (0.55, 0.85, 0.55, 1.0)

    def __init__(self, lobe_radius_mm: float = 30.0, lobe_offset_mm: float = 30.0, height_mm: float = 10.0,
                 name: str = "clover") -> None:
        radius = check_positive(name, "lobe_radius_mm", lobe_radius_mm)
        offset = check_positive(name, "lobe_offset_mm", lobe_offset_mm)
        if offset > radius:
            raise TouchlabError(
                f"object {name!r}: lobe_offset_mm={lobe_offset_mm} must not exceed lobe_radius_mm={lobe_radius_mm}, "
                "or the lobes leave a hole at the centre"
            )
        centres = [(offset, 0.0), (0.0, offset), (-offset, 0.0), (0.0, -offset)]
        lobes = [Point(c).buffer(radius, quad_segs=256) for c in centres]
        # The lobes only touch the centre point itself; the diamond between their centres fills it.
        outline = unary_union([*lobes, Polygon(centres)]).simplify(2e-6)
        super().__init__(outline, check_positive(name, "height_mm", height_mm), name=name)
