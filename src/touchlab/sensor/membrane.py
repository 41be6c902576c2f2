"""The skin draping over an edge: a max-product dilation of the indentation with exponential decay.

A tensioned skin pressed onto an object conforms to it where it touches and, past the object's
edge, does not drop at once to the free pad: it descends over a length ℓ set by its tension and the
gel under it (a membrane on an elastic foundation: w ∝ exp(−d/ℓ) at distance d from the contact).
``Drape`` gives w(x) = max over y of h(y)·exp(−|x − y|/ℓ) on the sample grid, the distance being
the 3×3 chamfer distance (1 cell to a side neighbour, √2 to a diagonal one): each step is a max of
the grid with its side and diagonal dilations (OpenCV), each times its decay factor.
"""
from __future__ import annotations

import math

import cv2
import numpy as np

REACH = 5.0  # dilation reach in decay lengths: the drape falls below exp(-5) = 0.7 % of the contact's depth
_SIDES = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
_DIAGONALS = np.array([[1, 0, 1], [0, 1, 0], [1, 0, 1]], dtype=np.uint8)


class Drape:
    """Drapes indentations given as the ``inside`` cells of a square grid of ``cell`` metres."""

    def __init__(self, inside: np.ndarray, cell: float, length: float) -> None:
        self.inside = inside
        self.length = float(length)
        self.steps = int(min(math.ceil(REACH * length / cell), max(inside.shape))) if length > 0 else 0
        self._side = np.float32(math.exp(-cell / length)) if length > 0 else np.float32(0)
        self._diagonal = np.float32(math.exp(-math.sqrt(2.0) * cell / length)) if length > 0 else np.float32(0)
        self._grid = np.zeros(inside.shape, dtype=np.float32)

    def __call__(self, h: np.ndarray) -> np.ndarray:
        """The draped uplift at the samples (same shape as ``h``, ≥ h everywhere; h itself if ℓ = 0)."""
        if not self.steps or not h.any():
            return h
        grid = self._grid
        grid[:] = 0.0
        grid[self.inside] = h
        for _ in range(self.steps):
            side = cv2.dilate(grid, _SIDES)
            side *= self._side
            diagonal = cv2.dilate(grid, _DIAGONALS)
            diagonal *= self._diagonal
            np.maximum(grid, side, out=grid)
            np.maximum(grid, diagonal, out=grid)
        return grid[self.inside]
