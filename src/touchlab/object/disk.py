"""The paper's 105 mm disk: a circular lamina with an analytic contour."""
from __future__ import annotations

import math

from touchlab.contour import Contour
from touchlab.object.planar import CONTOUR_SPACING, Arc, PlanarObject, check_positive, polygon_from_points, sample_path


class Disk(PlanarObject):
    """A disk of ``diameter_mm`` centred on the origin; its contour starts at 12 o'clock and runs CCW."""

    rgba = (0.92, 0.92, 0.88, 1.0)

    def __init__(self, diameter_mm: float = 105.0, height_mm: float = 10.0, name: str = "disk") -> None:
        self.radius = check_positive(name, "diameter_mm", diameter_mm) / 2
        height = check_positive(name, "height_mm", height_mm)
        self._arc = Arc((0.0, 0.0), self.radius, math.pi / 2, 2 * math.pi)
        outline = polygon_from_points(sample_path([self._arc], CONTOUR_SPACING, closed=True))
        super().__init__(outline, height, name=name)

    def build_contour(self) -> Contour:
        return Contour.from_polyline(sample_path([self._arc], CONTOUR_SPACING, closed=True), closed=True)
