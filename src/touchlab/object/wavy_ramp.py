"""A wavy ramp: a block whose top climbs at ``slope_deg`` along x with a sine wave on it,
z = h + x·tan α + A·sin(2πx/λ), so a follow along x meets changing tilt and curvature.
"""
from __future__ import annotations

import math

import numpy as np

from touchlab.errors import TouchlabError
from touchlab.object.solid import SolidSurface, check_number
from touchlab.object.surface import Route3D


class WavyRamp(SolidSurface):
    """A ``length_mm`` × ``width_mm`` block, ``height_mm`` high at its centre, rising and waving along x."""

    rgba = (0.9, 0.8, 0.62, 1.0)

    def __init__(self, length_mm: float = 180.0, width_mm: float = 80.0, height_mm: float = 35.0,
                 slope_deg: float = 8.0, amplitude_mm: float = 3.0, wavelength_mm: float = 50.0,
                 route_margin_mm: float = 25.0, compliance: float = 0.0, name: str = "wavy_ramp") -> None:
        self.length = check_number(name, "length_mm", length_mm, 0.0, 2000.0, low_open=True) * 1e-3
        self.width = check_number(name, "width_mm", width_mm, 0.0, 2000.0, low_open=True) * 1e-3
        self.mid_height = check_number(name, "height_mm", height_mm, 0.0, 1000.0, low_open=True) * 1e-3
        self.slope = math.tan(math.radians(check_number(name, "slope_deg", slope_deg, -45.0, 45.0, unit="deg")))
        self.amplitude = check_number(name, "amplitude_mm", amplitude_mm, 0.0, 100.0) * 1e-3
        self.wavenumber = 2 * math.pi / (check_number(name, "wavelength_mm", wavelength_mm, 1.0, 1e4) * 1e-3)
        lowest = self.mid_height - abs(self.slope) * self.length / 2 - self.amplitude
        if lowest <= 0:
            raise TouchlabError(f"object {name!r}: slope_deg={slope_deg} and amplitude_mm={amplitude_mm} take the "
                                f"top below the table; raise height_mm by more than {-lowest * 1e3:.1f}")
        self.margin = check_number(name, "route_margin_mm", route_margin_mm, 0.0, length_mm / 2) * 1e-3
        if 2 * self.margin >= self.length:
            raise TouchlabError(f"object {name!r}: route_margin_mm={route_margin_mm} leaves no route on "
                                f"length_mm={length_mm}; lower it below {length_mm / 2:g}")
        super().__init__(name, compliance)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        return (-self.length / 2, self.length / 2, -self.width / 2, self.width / 2)

    def surface_height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        top = self.mid_height + self.slope * x + self.amplitude * np.sin(self.wavenumber * x)
        return np.where((np.abs(x) <= self.length / 2) & (np.abs(y) <= self.width / 2), top, 0.0)

    def footprint_distance(self, x: np.ndarray, y: np.ndarray) -> np.ndarray | None:
        return np.maximum(np.abs(x) - self.length / 2, np.abs(y) - self.width / 2)

    def surface_normal(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(−f′(x), 0, 1), normalised, with f′ = tan α + A·k·cos(kx)."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        grad = self.slope + self.amplitude * self.wavenumber * np.cos(self.wavenumber * x)
        n = np.stack([-grad, np.zeros_like(x), np.ones_like(x)], axis=-1)
        return n / np.linalg.norm(n, axis=-1, keepdims=True)

    def build_route(self) -> Route3D:
        end = self.length / 2 - self.margin
        return self.line_route((-end, 0.0), (end, 0.0))
