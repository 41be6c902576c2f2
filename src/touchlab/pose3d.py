"""A sensor pose as a rotation and back, and the sensor axis: the 3-D geometry a pose servo plans in.

A :class:`~touchlab.pose.Pose` turns the sensor by R = Rz(yaw)·Ry(pitch)·Rx(roll) (extrinsic x-y-z,
as its quaternion); the sensor's axis (+z of the sensor frame, out of the pad) is R·e_z. A tilt
relative to a surface is given as the (roll, pitch) that would put the sensor in the same relation
to a level surface: the surface normal in the sensor frame is Rx(−roll)·Ry(−pitch)·e_z.
"""
from __future__ import annotations

import math

import numpy as np

from touchlab.pose import Pose, wrap_angle


def rotation_matrix(pose: Pose) -> np.ndarray:
    """The sensor frame's rotation R = Rz(yaw)·Ry(pitch)·Rx(roll) (columns: the sensor's x, y, z axes)."""
    return rot_z(pose.yaw) @ rot_y(pose.pitch) @ rot_x(pose.roll)


def rot_x(angle: float) -> np.ndarray:
    """Rotation by ``angle`` (rad) about x."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle: float) -> np.ndarray:
    """Rotation by ``angle`` (rad) about y."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: float) -> np.ndarray:
    """Rotation by ``angle`` (rad) about z."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation by ``angle`` (rad) about the unit vector ``axis`` (Rodrigues)."""
    k = np.asarray(axis, dtype=float)
    cross = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * cross + (1.0 - math.cos(angle)) * cross @ cross


def rotation_vector(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The rotation vector (axis × angle, rad) of the shortest turn taking unit vector ``a`` onto ``b``."""
    cross = np.cross(a, b)
    sine, cosine = float(np.linalg.norm(cross)), float(np.clip(np.dot(a, b), -1.0, 1.0))
    if sine < 1e-12:
        return np.zeros(3)
    return cross / sine * math.atan2(sine, cosine)


def rotate(vector: np.ndarray, rotation_vec: np.ndarray) -> np.ndarray:
    """``vector`` turned by the rotation vector ``rotation_vec`` (axis × angle, rad)."""
    angle = float(np.linalg.norm(rotation_vec))
    if angle < 1e-12:
        return np.asarray(vector, dtype=float)
    return axis_angle(rotation_vec / angle, angle) @ vector


def position(pose: Pose) -> np.ndarray:
    """The pad tip's position (m) as a 3-vector."""
    return np.array([pose.x, pose.y, pose.z])


def sensor_axis(pose: Pose) -> np.ndarray:
    """The sensor's axis (unit, out of the pad: up for an untilted sensor) in the work frame."""
    return rotation_matrix(pose)[:, 2]


def pose_from_matrix(point: np.ndarray, rotation: np.ndarray, yaw_near: float = 0.0) -> Pose:
    """The pose of a frame at ``point`` with rotation matrix ``rotation`` = Rz(yaw)·Ry(pitch)·Rx(roll), its yaw
    taken the nearest way round to ``yaw_near`` (so yaw can wind past ±π as a contour does)."""
    pitch = -math.asin(float(np.clip(rotation[2, 0], -1.0, 1.0)))
    roll = math.atan2(rotation[2, 1], rotation[2, 2])
    yaw = math.atan2(rotation[1, 0], rotation[0, 0])
    yaw = yaw_near + float(wrap_angle(yaw - yaw_near))
    return Pose(float(point[0]), float(point[1]), float(point[2]), roll, pitch, yaw)


def frame_with_axis(axis: np.ndarray, x_hint: np.ndarray) -> np.ndarray:
    """A rotation whose z column is ``axis`` and whose x column is ``x_hint`` made perpendicular to it."""
    z = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    x = np.asarray(x_hint, dtype=float) - np.dot(x_hint, z) * z
    if np.linalg.norm(x) < 1e-9:  # the hint lies along the axis: any perpendicular will do
        x = np.cross(z, [0.0, 1.0, 0.0]) if abs(z[1]) < 0.9 else np.cross(z, [1.0, 0.0, 0.0])
    x = x / np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def tilt_of(normal_in_sensor: np.ndarray) -> tuple[float, float]:
    """The (roll, pitch) relative to a surface whose unit normal in the sensor frame is ``normal_in_sensor``."""
    n = np.asarray(normal_in_sensor, dtype=float)
    return math.atan2(n[1], n[2]), -math.asin(float(np.clip(n[0], -1.0, 1.0)))


def normal_in_sensor(roll: float, pitch: float) -> np.ndarray:
    """The surface normal in the sensor frame for a tilt (roll, pitch) relative to it: inverse of :func:`tilt_of`."""
    return rot_x(-roll) @ rot_y(-pitch) @ np.array([0.0, 0.0, 1.0])
