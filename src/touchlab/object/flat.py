"""A flat slab far larger than the pad: every tap at its centre touches only the top surface.

The surface_3d task (depth and tilt of a flat surface) collects on it: ``tap_inset`` puts a
collection's r = 0 at the slab's centre, half a side in from the edge the collection faces.
"""
from __future__ import annotations

from shapely.geometry import box

from touchlab.object.planar import PlanarObject, check_positive


class Flat(PlanarObject):
    """A square slab ``size_mm`` a side and ``height_mm`` tall, centred on the origin."""

    rgba = (0.8, 0.82, 0.86, 1.0)

    def __init__(self, size_mm: float = 120.0, height_mm: float = 10.0, name: str = "flat") -> None:
        half = check_positive(name, "size_mm", size_mm) / 2
        height = check_positive(name, "height_mm", height_mm)
        super().__init__(box(-half, -half, half, half), height, name=name)
        self.tap_inset = half
