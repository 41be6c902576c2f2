"""The paper's 105 mm disk: a circular lamina with an analytic contour."""
from __future__ import annotations

import math

from touchlab.object.planar import Arc, PathObject, check_positive


class Disk(PathObject):
    """A disk of ``diameter_mm`` centred on the origin; its contour starts at 12 o'clock and runs CCW.
    ``compliance`` (0 = rigid, the paper's ABS disk) makes it give under the pad as a foam object does."""

    rgba = (0.92, 0.92, 0.88, 1.0)

    def __init__(self, diameter_mm: float = 105.0, height_mm: float = 10.0, compliance: float = 0.0,
                 name: str = "disk") -> None:
        self.radius = check_positive(name, "diameter_mm", diameter_mm) / 2
        height = check_positive(name, "height_mm", height_mm)
        super().__init__([Arc((0.0, 0.0), self.radius, math.pi / 2, 2 * math.pi)], height, name=name,
                         compliance=compliance)
