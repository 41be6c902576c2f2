"""The oracle pose perception: the true pose of the sensor relative to a 3-D surface or edge, from the
object's ground truth, to check the 3-D servo, motions and metrics without a model.

:func:`surface_contact` and :func:`edge_contact` are the truth a 3-D follow records at every contact;
:class:`PoseOraclePerception` reports them as the labels a pose model predicts (``pose_z``,
``pose_Rx``, ``pose_Ry`` and, on an edge, ``pose_x``, ``pose_Rz``; touchlab.convention, in m and rad).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from touchlab.convention import label_tilt
from touchlab.object.surface import Route3D, SurfaceObject
from touchlab.perception.base import PoseEstimate, PosePerception
from touchlab.pose import Pose
from touchlab.pose3d import position, rotation_matrix, tilt_of

#: Projections onto the surface that find the point of the top nearest the pad tip.
PROJECTIONS = 4


@dataclass(frozen=True)
class ContactTruth:
    """Where the sensor is relative to the surface (or edge) it follows.

    ``point`` and ``normal``: the surface point nearest the pad tip and its outward normal (work frame);
    ``depth``: the tip's depth below the surface along the normal (m, + = pressed in); ``roll``,
    ``pitch``: the sensor's tilt relative to the surface (rad, :func:`touchlab.pose3d.tilt_of`); on an
    edge ``offset`` (m, + = off the object, across the edge) and ``yaw`` (rad, the sensor's x axis from the
    edge normal about the surface normal: the paper's θ), NaN on a surface; ``edge_normal`` the unit
    direction across the edge (None on a surface)."""

    point: np.ndarray
    normal: np.ndarray
    depth: float
    roll: float
    pitch: float
    offset: float = math.nan
    yaw: float = math.nan
    edge_normal: np.ndarray | None = None

    @property
    def tilt(self) -> float:
        """The angle (rad) between the sensor's axis and the surface normal."""
        return math.acos(float(np.clip(math.cos(self.roll) * math.cos(self.pitch), -1.0, 1.0)))

    def estimate(self) -> PoseEstimate:
        """The truth as a pose model's labels (SI units, touchlab.convention signs)."""
        rx, ry = label_tilt(self.roll, self.pitch)
        values = {"pose_z": self.depth, "pose_Rx": rx, "pose_Ry": ry}
        if self.edge_normal is not None:
            values |= {"pose_x": self.offset, "pose_Rz": self.yaw}
        return PoseEstimate(values)


def relative_tilt(pose: Pose, normal: np.ndarray) -> tuple[float, float]:
    """The (roll, pitch) of the sensor at ``pose`` relative to a surface with outward ``normal``."""
    return tilt_of(rotation_matrix(pose).T @ normal)


def surface_contact(obj: SurfaceObject, pose: Pose) -> ContactTruth:
    """The truth on the top of ``obj``: the nearest surface point to the tip (by repeated projection onto
    the tangent plane under it), the depth along its normal and the sensor's tilt relative to it."""
    tip = position(pose)
    x, y = tip[0], tip[1]
    for _ in range(PROJECTIONS):
        point = np.array([x, y, float(obj.surface_height(np.asarray(x), np.asarray(y)))])
        normal = np.asarray(obj.surface_normal(np.asarray(x), np.asarray(y)), dtype=float).reshape(3)
        foot = tip + float(np.dot(point - tip, normal)) * normal
        x, y = foot[0], foot[1]
    depth = float(np.dot(point - tip, normal))
    roll, pitch = relative_tilt(pose, normal)
    return ContactTruth(point, normal, depth, roll, pitch)


def edge_point(route: Route3D, tip: np.ndarray, candidates: np.ndarray) -> tuple[int, float, np.ndarray, np.ndarray,
                                                                                  np.ndarray]:
    """The point of the route's polyline nearest ``tip`` among the segments starting at ``candidates``:
    the nearer end's index, the fraction along the segment and the interpolated point, surface normal and
    edge normal (unit; a surface route's "edge normal" is its right-hand side, direction × normal; an open
    route's last point starts no segment)."""
    points, n = route.points, len(route.points)
    candidates = np.asarray(candidates, dtype=int)
    ends = (candidates + 1) % n
    if not route.closed:
        keep = candidates < n - 1
        candidates, ends = candidates[keep], ends[keep]
    start, seg = points[candidates], points[ends] - points[candidates]
    t = np.clip(np.einsum("ij,ij->i", tip - start, seg) / np.maximum(np.einsum("ij,ij->i", seg, seg), 1e-18), 0, 1)
    gaps = tip - (start + t[:, None] * seg)
    best = int(np.argmin(np.einsum("ij,ij->i", gaps, gaps)))
    a, b, f = int(candidates[best]), int(ends[best]), float(t[best])
    normal = _blend(route.normals[a], route.normals[b], f)
    across = route.edge_normals if route.edge_normals is not None else np.cross(route.directions, route.normals)
    edge_normal = _blend(across[a], across[b], f)
    edge_normal = edge_normal - np.dot(edge_normal, normal) * normal
    edge_normal /= np.linalg.norm(edge_normal)
    return (a if f < 0.5 else b), f, start[best] + f * seg[best], normal, edge_normal


def _blend(u: np.ndarray, v: np.ndarray, fraction: float) -> np.ndarray:
    w = (1.0 - fraction) * u + fraction * v
    return w / np.linalg.norm(w)


def edge_contact(route: Route3D, pose: Pose, candidates: np.ndarray | None = None) -> tuple[int, ContactTruth]:
    """The truth on a 3-D edge: the followed route point's index and the sensor's offset across the edge,
    its depth below the top's tangent plane there, its tilt and its yaw from the edge normal."""
    tip = position(pose)
    if candidates is None:
        candidates = np.arange(len(route.points))
    index, _, point, normal, across = edge_point(route, tip, candidates)
    rotation = rotation_matrix(pose)
    roll, pitch = tilt_of(rotation.T @ normal)
    x_axis = rotation[:, 0]
    yaw = math.atan2(float(np.dot(np.cross(across, x_axis), normal)), float(np.dot(across, x_axis)))
    truth = ContactTruth(point, normal, float(np.dot(point - tip, normal)), roll, pitch,
                         float(np.dot(tip - point, across)), yaw, across)
    return index, truth


class PoseOraclePerception(PosePerception):
    """The true pose relative to the object's top (``follow_kind`` surface) or its 3-D edge (edge); the frames
    are not read. Built with the keyword ``surface``: the followed :class:`SurfaceObject`."""

    def __init__(self, surface: SurfaceObject, name: str = "pose_oracle") -> None:
        self.surface, self.name = surface, name

    def __call__(self, frames: np.ndarray, pose: Pose) -> PoseEstimate:
        if self.surface.follow_kind == "edge":
            return edge_contact(self.surface.route, pose)[1].estimate()
        return surface_contact(self.surface, pose).estimate()
