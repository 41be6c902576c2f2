"""Sensor poses in the work frame: position in metres, orientation as roll/pitch/yaw in radians."""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np


def wrap_angle(angle):
    """Angle(s) in radians wrapped into [−π, π) (floats or numpy arrays)."""
    return (angle + np.pi) % (2 * np.pi) - np.pi


@dataclass(frozen=True)
class Pose:
    """A sensor pose in the work frame (z up; z is the height of the pad tip).

    roll and pitch tilt the sensor about the work-frame x and y axes; yaw turns it about its own
    (vertical) axis, which is the paper's edge angle axis θ.
    """

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0

    @property
    def xy(self) -> np.ndarray:
        return np.array([self.x, self.y])

    def as_array(self) -> np.ndarray:
        return np.array([self.x, self.y, self.z, self.roll, self.pitch, self.yaw])

    @classmethod
    def from_array(cls, values: np.ndarray) -> "Pose":
        return cls(*[float(v) for v in values])

    def moved(self, **changes: float) -> "Pose":
        """A copy with some coordinates replaced (e.g. ``pose.moved(z=0.01)``)."""
        return replace(self, **changes)

    def interpolate(self, other: "Pose", fraction: float) -> "Pose":
        """Linear interpolation towards ``other`` (yaw along the shorter way round)."""
        a, b = self.as_array(), other.as_array()
        delta = b - a
        delta[5] = wrap_angle(delta[5])
        return Pose.from_array(a + fraction * delta)

    def quaternion(self) -> np.ndarray:
        """MuJoCo (w, x, y, z) quaternion of the extrinsic x-y-z rotation (roll, pitch, yaw)."""
        cr, sr = np.cos(self.roll / 2), np.sin(self.roll / 2)
        cp, sp = np.cos(self.pitch / 2), np.sin(self.pitch / 2)
        cy, sy = np.cos(self.yaw / 2), np.sin(self.yaw / 2)
        return np.array([
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ])
