"""A flat slab far larger than the pad: every tap at its centre touches only the top surface.

The surface_3d task (depth and tilt of a flat surface) collects on it. The slab is round, so
``tap_inset`` (its radius) puts a collection's r = 0 at the centre whichever way the collection faces.
"""
from __future__ import annotations

import math

from touchlab.object.planar import Arc, PathObject, check_positive


class Flat(PathObject):
    """A round slab ``diameter_mm`` across and ``height_mm`` tall, centred on the origin."""

    rgba = (0.8, 0.82, 0.86, 1.0)

    def __init__(self, diameter_mm: float = 150.0, height_mm: float = 10.0, name: str = "flat") -> None:
        radius = check_positive(name, "diameter_mm", diameter_mm) / 2
        height = check_positive(name, "height_mm", height_mm)
        super().__init__([Arc((0.0, 0.0), radius, math.pi / 2, 2 * math.pi)], height, name=name)
        self.tap_inset = radius
