"""A raster of an object's top-surface height over the table, sampled bilinearly under the pad."""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import cv2
import numpy as np

REMAP_WIDTH = 4096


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
        """Height (float32) at work-frame points (any matching shapes); 0 (the table) outside the raster.

        OpenCV's bilinear ``remap`` does the lookup (6x faster than the same interpolation in
        numpy; within 1 µm of it).
        """
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        count = x.size
        width = min(max(count, 1), REMAP_WIDTH)  # OpenCV maps must stay below 32767 a side
        rows = -(-count // width)
        maps = np.full((2, rows * width), -1.0, dtype=np.float32)  # padding samples fall outside
        maps[0, :count] = ((x.ravel() - self.origin[0]) / self.resolution)
        maps[1, :count] = ((y.ravel() - self.origin[1]) / self.resolution)
        heights = cv2.remap(self._heights32, maps[0].reshape(rows, width), maps[1].reshape(rows, width),
                            cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0.0)
        return heights.ravel()[:count].reshape(x.shape)

    @cached_property
    def _heights32(self) -> np.ndarray:
        return np.ascontiguousarray(self.heights, dtype=np.float32)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) in metres, for plotting."""
        rows, cols = self.heights.shape
        x0, y0 = self.origin
        return (x0, x0 + (cols - 1) * self.resolution, y0, y0 + (rows - 1) * self.resolution)
