"""Exact ground-truth contours: densely sampled points with unit tangents and outward normals."""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.spatial import cKDTree

from touchlab.errors import TouchlabError


class Polyline:
    """Lengths along a sampled path of ``points`` (n, 2 or 3), m; ``closed`` adds the segment back to the start.
    Shared by the planar :class:`Contour` and the 3-D route of ``touchlab.object.surface``."""

    points: np.ndarray
    closed: bool

    @cached_property
    def segment_lengths(self) -> np.ndarray:
        nxt = np.roll(self.points, -1, axis=0) if self.closed else self.points[1:]
        cur = self.points if self.closed else self.points[:-1]
        return np.linalg.norm(nxt - cur, axis=1)

    @property
    def length(self) -> float:
        """Total length in metres (a closed path includes the closing segment)."""
        return float(self.segment_lengths.sum())

    @cached_property
    def arc_length(self) -> np.ndarray:
        """Cumulative distance along the path at each point, starting at 0."""
        return np.concatenate([[0.0], np.cumsum(self.segment_lengths)])[: len(self.points)]


@dataclass(frozen=True, eq=False)
class Contour(Polyline):
    """An object's edge in its own frame (metres), traversed in the direction of ``tangents``.

    ``normals`` point away from the object (into free space), so a positive radial offset r puts
    the sensor off the object, as in the paper (r from −6 mm on the object to +9 mm off it).
    """

    points: np.ndarray
    tangents: np.ndarray
    normals: np.ndarray
    closed: bool

    def __post_init__(self) -> None:
        n = len(self.points)
        if n < 3:
            raise TouchlabError(f"a contour needs at least 3 points, got {n}")
        for name in ("points", "tangents", "normals"):
            arr = getattr(self, name)
            if arr.shape != (n, 2) or not np.all(np.isfinite(arr)):
                raise TouchlabError(f"contour {name} must be a finite ({n}, 2) array, got shape {arr.shape}")

    @classmethod
    def from_polyline(cls, points: np.ndarray, closed: bool, outward_side: float = 1.0) -> "Contour":
        """Tangents by central differences; normals = tangent turned clockwise × ``outward_side``.

        For a counter-clockwise closed outline the clockwise turn points outward; pass
        ``outward_side=-1`` for a clockwise one.
        """
        pts = np.asarray(points, dtype=float)
        if closed and np.allclose(pts[0], pts[-1]):
            pts = pts[:-1]
        if closed:
            diff = np.roll(pts, -1, axis=0) - np.roll(pts, 1, axis=0)
        else:
            diff = np.gradient(pts, axis=0)
        norm = np.linalg.norm(diff, axis=1, keepdims=True)
        if np.any(norm == 0):
            raise TouchlabError("contour has repeated consecutive points; remove duplicates")
        tangents = diff / norm
        normals = outward_side * np.stack([tangents[:, 1], -tangents[:, 0]], axis=1)
        return cls(pts, tangents, normals, closed)

    @cached_property
    def _tree(self) -> cKDTree:
        return cKDTree(self.points)

    def nearest(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Index of the nearest contour point and signed offset along its normal (+ = off the object)."""
        xy = np.atleast_2d(np.asarray(xy, dtype=float))
        _, idx = self._tree.query(xy)
        offset = np.einsum("ij,ij->i", xy - self.points[idx], self.normals[idx])
        return idx, offset

    def index_at(self, distance: float) -> int:
        """Index of the point ``distance`` metres along the contour from its start (wraps if closed)."""
        if self.closed:
            distance = distance % self.length
        return int(np.clip(np.searchsorted(self.arc_length, distance), 0, len(self.points) - 1))

    def index_facing(self, angle: float) -> int:
        """Index of the point whose outward normal points closest to ``angle`` (radians, work frame)."""
        angles = np.arctan2(self.normals[:, 1], self.normals[:, 0])
        from touchlab.pose import wrap_angle

        return int(np.argmin(np.abs(wrap_angle(angles - angle))))

    def edge_pose(self, index: int, r: float, theta: float, z: float = 0.0,
                  roll: float = 0.0, pitch: float = 0.0) -> "Pose":
        """Sensor pose ``r`` metres off the edge along the outward normal, turned ``theta`` from it.

        This is the paper's edge frame: (0, 0) centres the pad on the edge with the pin lattice
        aligned to the normal; r > 0 is off the object.
        """
        from touchlab.pose import Pose

        x, y = self.points[index] + r * self.normals[index]
        return Pose(float(x), float(y), z, roll, pitch, self.normal_angle(index) + theta)

    def normal_angle(self, index: int) -> float:
        """Direction (radians, work frame) of the outward normal at a point."""
        nx, ny = self.normals[index]
        return float(np.arctan2(ny, nx))
