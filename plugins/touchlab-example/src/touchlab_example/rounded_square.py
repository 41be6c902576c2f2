"""A rounded square lamina: the example of adding a new object class from outside touchlab."""
from __future__ import annotations

from shapely.geometry import box

from touchlab.errors import TouchlabError
from touchlab.object.planar import PlanarObject


class RoundedSquare(PlanarObject):
    """A square of side ``side_mm`` whose corners are rounded to ``corner_radius_mm``."""

    rgba = (0.55, 0.75, 0.9, 1.0)

    def __init__(self, side_mm: float = 80.0, corner_radius_mm: float = 10.0, height_mm: float = 10.0,
                 name: str = "rounded_square") -> None:
        if not side_mm > 0:
            raise TouchlabError(f"rounded_square: side_mm={side_mm!r} must be positive")
        if not 0 <= corner_radius_mm < side_mm / 2:
            raise TouchlabError(
                f"rounded_square: corner_radius_mm={corner_radius_mm!r} must be in [0, side_mm/2 = {side_mm / 2})")
        half = side_mm / 2e3 - corner_radius_mm / 1e3
        outline = box(-half, -half, half, half).buffer(corner_radius_mm / 1e3, quad_segs=64)
        super().__init__(outline, height=height_mm / 1e3, name=name)
