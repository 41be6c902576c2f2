"""3-D objects for surface and 3-D edge following: a curved top surface and a route over it, with the
ground truth (surface point, outward normal, direction of travel) a 3-D follow is measured against.

A :class:`SurfaceObject` is still a :class:`~touchlab.object.base.TactileObject` (its top is a height
field z = f(x, y), which the height raster, the collision height field and the sensors already use),
and adds what a pose-based servo needs: the exact height and normal anywhere on the top, and the
:class:`Route3D` to traverse. ``follow_kind`` says what the route is: ``"surface"`` (a path across the
top, the sensor held normal to it at a depth) or ``"edge"`` (a 3-D edge, the sensor held on it).
"""
from __future__ import annotations

from abc import abstractmethod
from dataclasses import dataclass
from functools import cached_property
from typing import ClassVar

import numpy as np
from scipy.spatial import cKDTree

from touchlab.contour import Contour, Polyline
from touchlab.errors import TouchlabError
from touchlab.heightmap import HeightMap
from touchlab.object.base import TactileObject

FOLLOW_KINDS = ("surface", "edge")


def unit_rows(vectors: np.ndarray) -> np.ndarray:
    """Each row of ``vectors`` scaled to unit length (rows of zero length are refused)."""
    vectors = np.asarray(vectors, dtype=float)
    norm = np.linalg.norm(vectors, axis=-1, keepdims=True)
    if np.any(norm == 0):
        raise TouchlabError("a route or normal has a zero-length direction; remove repeated points")
    return vectors / norm


@dataclass(frozen=True, eq=False)
class Route3D(Polyline):
    """A route in the object's frame (m): ``points`` (n, 3) on the surface, unit ``directions`` (n, 3) of
    travel (tangent to the surface), unit outward surface ``normals`` (n, 3) and, for an edge, unit
    ``edge_normals`` (n, 3): the direction in the top's tangent plane pointing off the object across the
    edge (None for a surface route). ``closed``: the route returns to its start (a rim)."""

    points: np.ndarray
    directions: np.ndarray
    normals: np.ndarray
    closed: bool = False
    edge_normals: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = len(self.points)
        if n < 2:
            raise TouchlabError(f"a 3-D route needs at least 2 points, got {n}")
        arrays = {"points": self.points, "directions": self.directions, "normals": self.normals}
        if self.edge_normals is not None:
            arrays["edge_normals"] = self.edge_normals
        for name, arr in arrays.items():
            if np.shape(arr) != (n, 3) or not np.all(np.isfinite(arr)):
                raise TouchlabError(f"route {name} must be a finite ({n}, 3) array, got shape {np.shape(arr)}")

    @classmethod
    def from_points(cls, points: np.ndarray, normals: np.ndarray, closed: bool = False,
                    edge_normals: np.ndarray | None = None) -> "Route3D":
        """A route through ``points`` with directions by central differences, projected onto each
        point's tangent plane (so direction ⟂ normal)."""
        pts = np.asarray(points, dtype=float)
        normals = unit_rows(normals)
        diff = (np.roll(pts, -1, axis=0) - np.roll(pts, 1, axis=0)) if closed else np.gradient(pts, axis=0)
        diff = diff - np.einsum("ij,ij->i", diff, normals)[:, None] * normals
        return cls(pts, unit_rows(diff), normals, closed, None if edge_normals is None else unit_rows(edge_normals))

    @cached_property
    def _tree(self) -> cKDTree:
        return cKDTree(self.points)

    def nearest(self, point: np.ndarray) -> int:
        """Index of the route point nearest a 3-D ``point`` (m, object frame)."""
        return int(self._tree.query(np.asarray(point, dtype=float).reshape(3))[1])


class SurfaceObject(TactileObject):
    """An object with a curved top z = :meth:`surface_height` (x, y) and a 3-D :attr:`route` over it.

    Subclasses give the exact height and outward normal of the top (vectorised over x, y arrays),
    the route, the footprint ``extent`` and their MuJoCo geometry (the base's height-field collision
    works for any of them). The planar ``contour`` is the route seen from above, for pictures and the
    planar tools; the 3-D follow reads the route.
    """

    #: What the route is: "surface" (follow across the top) or "edge" (follow a 3-D edge).
    follow_kind: ClassVar[str] = "surface"

    @property
    @abstractmethod
    def extent(self) -> tuple[float, float, float, float]:
        """The footprint (x_min, x_max, y_min, y_max), m: the top is rastered over it, 0 outside."""

    @abstractmethod
    def surface_height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Height (m above the table) of the top at work-frame points (any matching shapes)."""

    @abstractmethod
    def surface_normal(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Unit outward normal (..., 3) of the top at work-frame points (any matching shapes)."""

    @abstractmethod
    def build_route(self) -> Route3D:
        """Compute the route to follow (called once; use ``route``)."""

    @cached_property
    def route(self) -> Route3D:
        route = self.build_route()
        if self.follow_kind not in FOLLOW_KINDS:
            raise TouchlabError(f"object {self.name}: follow_kind={self.follow_kind!r}; choose one of {FOLLOW_KINDS}")
        if self.follow_kind == "edge" and route.edge_normals is None:
            raise TouchlabError(f"object {self.name} follows an edge but its route has no edge_normals")
        return route

    def build_contour(self) -> Contour:
        """The route seen from above (a planar contour of its x, y), for pictures and planar tools."""
        xy = self.route.points[:, :2]
        keep = np.concatenate([[True], np.linalg.norm(np.diff(xy, axis=0), axis=1) > 1e-9])
        return Contour.from_polyline(xy[keep], self.route.closed)

    def build_height_map(self, resolution: float) -> HeightMap:
        """The top's height sampled on a grid over ``extent`` (0 outside the footprint)."""
        x0, x1, y0, y1 = self.extent
        xs = np.arange(x0, x1 + resolution / 2, resolution)
        ys = np.arange(y0, y1 + resolution / 2, resolution)
        gx, gy = np.meshgrid(xs, ys)
        heights = np.clip(self.surface_height(gx, gy), 0.0, None)
        return HeightMap(heights.astype(np.float64), (float(xs[0]), float(ys[0])), resolution)

    def surface_z(self) -> float:
        """The height of the route's start: where a 3-D follow begins."""
        return float(self.route.points[0, 2])

    def depth_below_top(self, x: float, y: float, z: float) -> float:
        """Depth (m) of (x, y, z) below the top under it, along the top's normal there (exact on a plane)."""
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        normal_z = float(np.asarray(self.surface_normal(x, y)).reshape(3)[2])
        return (float(self.surface_height(x, y)) - z) * normal_z
