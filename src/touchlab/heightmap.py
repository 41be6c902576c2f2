"""A raster of an object's top-surface height over the table, sampled bilinearly under the pad."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class HeightMap:
    """Heights (metres above the table) on a regular grid; cell (i, j) is at origin + (j, i)·resolution.

    Bilinear sampling turns a step edge into a ramp one cell wide, so with a fine raster the
    sampled height changes smoothly as the sensor moves by less than a cell.
    """

    heights: np.ndarray
    origin: tuple[float, float]
    resolution: float

    def sample(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Height at work-frame points (any matching shapes); 0 (the table) outside the raster."""
        h = self.heights
        fx = (np.asarray(x) - self.origin[0]) / self.resolution
        fy = (np.asarray(y) - self.origin[1]) / self.resolution
        j0 = np.floor(fx).astype(np.intp)
        i0 = np.floor(fy).astype(np.intp)
        tx, ty = fx - j0, fy - i0
        rows, cols = h.shape
        inside = (j0 >= 0) & (i0 >= 0) & (j0 < cols - 1) & (i0 < rows - 1)
        j0c = np.clip(j0, 0, cols - 2)
        i0c = np.clip(i0, 0, rows - 2)
        top = h[i0c, j0c] * (1 - tx) + h[i0c, j0c + 1] * tx
        bottom = h[i0c + 1, j0c] * (1 - tx) + h[i0c + 1, j0c + 1] * tx
        return np.where(inside, top * (1 - ty) + bottom * ty, 0.0)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) in metres, for plotting."""
        rows, cols = self.heights.shape
        x0, y0 = self.origin
        return (x0, x0 + (cols - 1) * self.resolution, y0, y0 + (rows - 1) * self.resolution)
