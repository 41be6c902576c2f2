"""The object plugin interface: what a touchable object must tell the rest of touchlab."""
from __future__ import annotations

from abc import ABC, abstractmethod
from functools import cached_property
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from touchlab.contour import Contour
from touchlab.heightmap import HeightMap

if TYPE_CHECKING:
    from shapely.geometry import Polygon

#: Raster spacing (m) of the height field a non-planar object collides through (:meth:`TactileObject.add_collision_to_spec`).
COLLISION_RESOLUTION = 5e-4


class TactileObject(ABC):
    """An object resting on the table (z = 0) with its frame at the table, centred on the object.

    Subclasses give the exact edge to follow, their MuJoCo geometry and the height of their top
    surface; ``compliance`` (0 = rigid) tells the sensor how much the object gives under the pad.
    ``outline`` (a planar object's footprint, None for the base) and ``rgba`` (its colour) are for
    pictures and for collision geometry.
    """

    name: str = "object"
    height: float = 0.01
    compliance: float = 0.0
    #: The footprint as a shapely Polygon (object frame, m) for an object that is an extruded outline; None: none.
    outline: Polygon | None = None
    #: Colour (red, green, blue, alpha in [0, 1]) of the object in renders and plots.
    rgba: tuple[float, float, float, float] = (0.8, 0.8, 0.8, 1.0)
    #: How far inside the edge (m, against the outward normal) a collection's r = 0 lies: 0 taps on
    #: the edge (the paper's protocol); a surface object sets it so taps see only its top.
    tap_inset: float = 0.0

    @abstractmethod
    def build_contour(self) -> Contour:
        """Compute the ground-truth contour (called once; use ``contour``)."""

    @abstractmethod
    def add_to_spec(self, spec: mujoco.MjSpec) -> None:
        """Add this object's geoms to ``spec.worldbody`` (names prefixed with ``self.name``)."""

    def add_collision_to_spec(self, spec: mujoco.MjSpec, group: int) -> list[mujoco.MjsGeom]:
        """Add geoms a body in ``spec`` can press against (``group``, not drawn with the visual geoms) and
        return them; the base adds a height field of the object's raster, which works for any top surface.
        MuJoCo rescales a height field's data to [0, 1], so its lowest cell sits at the geom's origin."""
        raster = self.height_map(COLLISION_RESOLUTION)
        heights = np.asarray(raster.heights, dtype=np.float32)
        low = float(heights.min())
        span = max(float(heights.max()) - low, 1e-6)
        x0, x1, y0, y1 = raster.extent
        field = spec.add_hfield(name=f"{self.name}_collision", nrow=heights.shape[0], ncol=heights.shape[1],
                                size=[(x1 - x0) / 2, (y1 - y0) / 2, span, 1e-3],
                                userdata=((heights - low) / span).ravel().tolist())
        geom = spec.worldbody.add_geom(name=f"{self.name}_collision", type=mujoco.mjtGeom.mjGEOM_HFIELD,
                                       hfieldname=field.name, pos=[(x0 + x1) / 2, (y0 + y1) / 2, low], group=group)
        return [geom]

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

    def depth_below_top(self, x: float, y: float, z: float) -> float:
        """How deep (m) the point (x, y, z) is below the object's top, for the robots' depth limit; the base
        measures from :meth:`surface_z` (a curved top measures from itself there)."""
        return self.surface_z() - z
