"""What the built-in 3-D surface objects share: checked config numbers, an anti-aliased footprint, a visual
height field in MuJoCo and routes laid over the top along a line or a polyline seen from above.

Each shape (``dome``, ``saddle``, ...) subclasses :class:`SolidSurface` and gives only its analytic top,
normal, footprint and route; the base's height-field collision (``TactileObject.add_collision_to_spec``)
and this module's visual height field make it a MuJoCo object with no per-shape geometry code.
"""
from __future__ import annotations

import math

import mujoco
import numpy as np

from touchlab.errors import TouchlabError
from touchlab.heightmap import HeightMap
from touchlab.object.base import COLLISION_RESOLUTION
from touchlab.object.planar import OBJECT_GEOM_GROUP
from touchlab.object.surface import Route3D, SurfaceObject

#: Metres between the points of a route laid over the top.
ROUTE_SPACING = 5e-4
#: Metres of table rastered around an object's footprint.
FOOTPRINT_MARGIN = 0.01
#: Metres by which a point computed to lie on a footprint's edge may miss it and still be on the top.
ON_EDGE = 1e-9
#: Metres the visual height field is lowered (its top raised as much): the table's cells hide under the floor.
SUNK = 5e-4


def check_number(obj_name: str, key: str, value: object, low: float = -math.inf, high: float = math.inf,
                 low_open: bool = False, unit: str = "mm") -> float:
    """``value`` as a float within [low, high] (or (low, high] with ``low_open``), else a TouchlabError
    naming the object, the key, the value and the range; the number is returned as given (not converted)."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise TouchlabError(f"object {obj_name!r}: {key}={value!r} must be a number ({unit})") from None
    ok = math.isfinite(number) and (number > low if low_open else number >= low) and number <= high
    if not ok:
        bracket = "(" if low_open else "["
        raise TouchlabError(f"object {obj_name!r}: {key}={value!r} is out of range; set it within "
                            f"{bracket}{low:g}, {high:g}] {unit}")
    return number


def check_name(name: object) -> str:
    """The object's name, refused unless a non-empty string."""
    if not isinstance(name, str) or not name:
        raise TouchlabError(f"object key name={name!r} must be a non-empty string")
    return name


class SolidSurface(SurfaceObject):
    """A :class:`SurfaceObject` drawn as a height field of its top, with a footprint edge rastered
    anti-aliased (one cell wide, as the planar objects' are) when ``footprint_distance`` gives one.

    Subclasses call ``super().__init__(name, compliance)`` and give ``extent``, ``surface_height``,
    ``surface_normal`` and ``build_route``; ``height`` becomes the top's highest point.
    """

    def __init__(self, name: str, compliance: float = 0.0) -> None:
        self.name = check_name(name)
        self.compliance = check_number(name, "compliance", compliance, 0.0, 1.0, unit="(0 = rigid)")
        x0, x1, y0, y1 = self.extent
        gx, gy = np.meshgrid(np.linspace(x0, x1, 201), np.linspace(y0, y1, 201))
        self.height = float(np.max(self.surface_height(gx, gy)))

    def footprint_distance(self, x: np.ndarray, y: np.ndarray) -> np.ndarray | None:
        """Signed distance (m, negative inside) to the edge of the footprint, where the top drops to the
        table in a wall; None (the default) where the top meets the table by itself."""
        return None

    def build_height_map(self, resolution: float) -> HeightMap:
        """The top on a grid over ``extent`` plus a margin, 0 off the footprint, its wall one cell wide."""
        if not math.isfinite(resolution) or resolution <= 0:
            raise TouchlabError(f"height-map resolution {resolution!r} m must be finite and positive")
        x0, x1, y0, y1 = self.extent
        xs = np.arange(x0 - FOOTPRINT_MARGIN, x1 + FOOTPRINT_MARGIN + resolution / 2, resolution)
        ys = np.arange(y0 - FOOTPRINT_MARGIN, y1 + FOOTPRINT_MARGIN + resolution / 2, resolution)
        gx, gy = np.meshgrid(xs, ys)
        heights = np.clip(self.surface_height(gx, gy), 0.0, None)
        distance = self.footprint_distance(gx, gy)
        if distance is not None:
            heights = heights * np.clip(0.5 - distance / resolution, 0.0, 1.0)
        return HeightMap(np.ascontiguousarray(heights, dtype=np.float64), (float(xs[0]), float(ys[0])), resolution)

    def add_to_spec(self, spec: mujoco.MjSpec) -> None:
        """The top as a visual height field (group 1, no collisions), which the depth camera renders."""
        add_height_field(spec, f"{self.name}_geom", self.height_map(COLLISION_RESOLUTION), OBJECT_GEOM_GROUP,
                         self.rgba)

    def line_route(self, start_xy: tuple[float, float], end_xy: tuple[float, float]) -> Route3D:
        """A surface route over the top above the straight line from ``start_xy`` to ``end_xy`` (m)."""
        return self.polyline_route(np.array([start_xy, end_xy], dtype=float))

    def polyline_route(self, xy: np.ndarray, closed: bool = False) -> Route3D:
        """A surface route over the top above the plan polyline ``xy`` (m, (n, 2)), resampled every
        ``ROUTE_SPACING`` of 3-D length with the exact heights and normals."""
        fine = resample_polyline(np.asarray(xy, dtype=float), ROUTE_SPACING / 16, closed)
        fine = np.vstack([fine, fine[:1]]) if closed else fine
        z = self.surface_height(fine[:, 0], fine[:, 1])
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(np.column_stack([fine, z]), axis=0), axis=1))])
        count = max(2, math.ceil(s[-1] / ROUTE_SPACING) + (0 if closed else 1))
        at = np.arange(count) * s[-1] / count if closed else np.linspace(0.0, s[-1], count)
        x, y = np.interp(at, s, fine[:, 0]), np.interp(at, s, fine[:, 1])
        points = np.column_stack([x, y, self.surface_height(x, y)])
        return Route3D.from_points(points, self.surface_normal(x, y), closed=closed)


def resample_polyline(xy: np.ndarray, spacing: float, closed: bool = False) -> np.ndarray:
    """Points every ~``spacing`` along the polyline ``xy`` (n, 2), its vertices kept."""
    if xy.ndim != 2 or xy.shape[1] != 2 or len(xy) < 2:
        raise TouchlabError(f"a route needs at least 2 (x, y) points, got shape {xy.shape}")
    ring = np.vstack([xy, xy[:1]]) if closed else xy
    chunks = []
    for a, b in zip(ring[:-1], ring[1:], strict=True):
        n = max(1, math.ceil(np.linalg.norm(b - a) / spacing))
        chunks.append(a + np.outer(np.arange(n) / n, b - a))
    if not closed:
        chunks.append(ring[-1:])
    return np.concatenate(chunks)


def add_height_field(spec: mujoco.MjSpec, name: str, raster: HeightMap, group: int,
                     rgba: tuple[float, float, float, float]) -> mujoco.MjsGeom:
    """A visual (non-colliding) height-field geom of ``raster`` on the world body of ``spec``; its cells at
    the table's height sit ``SUNK`` below the floor, so that the floor, not they, is drawn there.

    MuJoCo rescales a height field's data to [0, 1], so the lowest cell is put at the geom's origin and the
    span between the lowest and highest is the elevation scale: every cell keeps its height in metres.
    """
    heights = np.asarray(raster.heights, dtype=np.float64)
    heights = np.where(heights > 0, heights, -SUNK)
    low, high = float(heights.min()), float(heights.max())
    span = max(high - low, 1e-6)
    x0, x1, y0, y1 = raster.extent
    field = spec.add_hfield(name=name, nrow=heights.shape[0], ncol=heights.shape[1],
                            size=[(x1 - x0) / 2, (y1 - y0) / 2, span, 1e-3],
                            userdata=((heights - low) / span).ravel().tolist())
    return spec.worldbody.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname=field.name,
                                   pos=[(x0 + x1) / 2, (y0 + y1) / 2, low], group=group, contype=0,
                                   conaffinity=0, rgba=list(rgba))
