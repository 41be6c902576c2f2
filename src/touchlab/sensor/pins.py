"""The TacTip pin lattice: a hexagonal grid or concentric rings of pins mapped onto the hemispherical pad by arc length.

The published TacTips have their pins on concentric rings (1 centre pin and 6·k pins on ring k: 127 pins
on 6 rings, 331 on 10); the hexagonal grid (the same counts, hexagons instead of circles) is touchlab's
original layout and stays the default.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

PIN_LAYOUTS = ("hex", "rings")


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


def six_k_ring_pins(rings: int) -> list[int]:
    """Pins on each ring of a TacTip skin around its centre pin: 6·k on ring k (6 rings → 127 pins, 10 → 331)."""
    return [6 * k for k in range(1, rings + 1)]


def ring_lattice(ring_pins: Sequence[int]) -> np.ndarray:
    """Planar concentric rings (unit spacing): a centre pin, then ``ring_pins[k - 1]`` pins evenly spaced on
    the circle of radius k, the first of each ring on the +x axis (so 6·k rings line up in six spokes)."""
    points = [np.zeros((1, 2))]
    for k, count in enumerate(ring_pins, start=1):
        azimuth = 2.0 * np.pi * np.arange(count) / count
        points.append(k * np.column_stack([np.cos(azimuth), np.sin(azimuth)]))
    return np.vstack(points)


def planar_layout(layout: str, rings: int, ring_pins: Sequence[int] | None = None) -> np.ndarray:
    """The planar pin places of ``layout`` (one of PIN_LAYOUTS) with ``rings`` rings around the centre pin,
    outermost at radius ``rings``: ``hex_lattice`` or ``ring_lattice`` (6·k pins per ring unless ``ring_pins``)."""
    if layout == "hex":
        return hex_lattice(rings)
    return ring_lattice(six_k_ring_pins(rings) if ring_pins is None else ring_pins)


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


def pin_lattice(pad_radius: float, rings: int, max_polar: float, length: float,
                flat: np.ndarray | None = None) -> PinLattice:
    """Map the planar pins ``flat`` (default ``hex_lattice(rings)``) onto the hemisphere: planar radius ∝ arc
    length, radius ``rings`` (the outermost ring) at ``max_polar``."""
    base, normal = on_hemisphere(hex_lattice(rings) if flat is None else flat, pad_radius, rings, max_polar)
    return PinLattice(base, normal, float(length))
