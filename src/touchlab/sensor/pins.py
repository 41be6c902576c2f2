"""The TacTip pin lattice: a hexagonal grid of pins mapped onto the hemispherical pad by arc length."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def hex_lattice(rings: int) -> np.ndarray:
    """Planar hexagonal lattice (unit spacing) of ``1 + 3·rings·(rings + 1)`` points, rows along x."""
    points = [
        (q + r / 2.0, r * np.sqrt(3.0) / 2.0)
        for r in range(-rings, rings + 1)
        for q in range(-rings, rings + 1)
        if abs(q + r) <= rings
    ]
    return np.array(points, dtype=float)


@dataclass(frozen=True, eq=False)
class PinLattice:
    """Pins in the sensor frame (origin at the pad tip, z along the sensor axis), metres.

    ``base`` is where each pin meets the pad surface, ``normal`` the inward unit surface normal
    (towards the hemisphere's centre) and ``length`` how far each pin reaches into the pad.
    """

    base: np.ndarray
    normal: np.ndarray
    length: float

    @property
    def rest_tips(self) -> np.ndarray:
        """Pin tips with the pad undeformed."""
        return self.base + self.length * self.normal

    def __len__(self) -> int:
        return len(self.base)


def hex_ring(points: np.ndarray) -> np.ndarray:
    """Which hexagonal ring (0 = centre) each point of a unit-spacing ``hex_lattice`` lies on."""
    r = np.rint(points[:, 1] / (np.sqrt(3.0) / 2.0))
    q = np.rint(points[:, 0] - r / 2.0)
    return np.maximum.reduce([np.abs(q), np.abs(r), np.abs(q + r)]).astype(int)


def on_hemisphere(flat: np.ndarray, pad_radius: float, rings: int, max_polar: float) -> tuple[np.ndarray, np.ndarray]:
    """Planar lattice points → points on the hemisphere (tip at the origin) and their inward normals.

    Planar radius maps to polar angle (arc length): radius ``rings`` lands at ``max_polar``.
    """
    radius = np.hypot(flat[:, 0], flat[:, 1])
    azimuth = np.arctan2(flat[:, 1], flat[:, 0])
    polar = radius / rings * max_polar
    sin_p, cos_p = np.sin(polar), np.cos(polar)
    points = np.stack([
        pad_radius * sin_p * np.cos(azimuth),
        pad_radius * sin_p * np.sin(azimuth),
        pad_radius * (1.0 - cos_p),
    ], axis=1)
    normals = np.stack([-sin_p * np.cos(azimuth), -sin_p * np.sin(azimuth), cos_p], axis=1)
    return points, normals


def pin_lattice(pad_radius: float, rings: int, max_polar: float, length: float) -> PinLattice:
    """Map ``hex_lattice(rings)`` onto the hemisphere: planar radius ∝ arc length, outermost ring at ``max_polar``."""
    base, normal = on_hemisphere(hex_lattice(rings), pad_radius, rings, max_polar)
    return PinLattice(base, normal, float(length))
