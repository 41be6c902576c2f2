"""The object plugin interface: what a touchable object must tell the rest of touchlab."""
from __future__ import annotations

from abc import ABC, abstractmethod
from functools import cached_property

import mujoco

from touchlab.contour import Contour
from touchlab.heightmap import HeightMap


class TactileObject(ABC):
    """An object resting on the table (z = 0) with its frame at the table, centred on the object.

    Subclasses give the exact edge to follow, their MuJoCo geometry and the height of their top
    surface; ``compliance`` (0 = rigid) tells the sensor how much the object gives under the pad.
    """

    name: str = "object"
    height: float = 0.01
    compliance: float = 0.0
    #: How far inside the edge (m, against the outward normal) a collection's r = 0 lies: 0 taps on
    #: the edge (the paper's protocol); a surface object sets it so taps see only its top.
    tap_inset: float = 0.0

    @abstractmethod
    def build_contour(self) -> Contour:
        """Compute the ground-truth contour (called once; use ``contour``)."""

    @abstractmethod
    def add_to_spec(self, spec: mujoco.MjSpec) -> None:
        """Add this object's geoms to ``spec.worldbody`` (names prefixed with ``self.name``)."""

    @abstractmethod
    def build_height_map(self, resolution: float) -> HeightMap:
        """Raster of the top-surface height (metres above the table) at ``resolution`` metres."""

    @cached_property
    def contour(self) -> Contour:
        return self.build_contour()

    def height_map(self, resolution: float = 2e-4) -> HeightMap:
        """Cached height raster; the fast sensor samples it under the pad."""
        cache = self.__dict__.setdefault("_height_maps", {})
        if resolution not in cache:
            cache[resolution] = self.build_height_map(resolution)
        return cache[resolution]

    def surface_z(self) -> float:
        """Nominal top-surface height that taps and slides are measured from."""
        return self.height
