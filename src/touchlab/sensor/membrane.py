"""The skin draping past an object's edge: it leaves the object at the edge's depth and falls off.

A tensioned skin pressed onto an object conforms to it where it touches. Where the contact ends
at a cliff (an object's edge) rather than where the skin leaves the surface tangentially, the skin
does not drop at once to the free pad: it descends over a length ℓ set by its tension and the gel
under it (a membrane on an elastic foundation, w ∝ exp(−d/ℓ)). ``Drape`` lifts every sample off the
contact to h(c)·exp(−d/ℓ), c being the nearest contact sample and d its distance (OpenCV's
labelled distance transform, 5×5 mask), and keeps the indentation itself where that is higher.
"""
from __future__ import annotations

import cv2
import numpy as np


class Drape:
    """Drapes indentations given as the ``inside`` cells of a square grid of ``cell`` metres."""

    def __init__(self, inside: np.ndarray, cell: float, length: float) -> None:
        self.inside = inside
        self.length = float(length)
        self._decay = np.float32(-cell / length) if length > 0 else np.float32(0)
        self._grid = np.zeros(inside.shape, dtype=np.float32)
        self._depth_of = np.zeros(inside.size + 1, dtype=np.float32)  # by label: one per contact cell at most

    def __call__(self, h: np.ndarray) -> np.ndarray:
        """The draped uplift at the samples (same shape as ``h``, ≥ h everywhere; h itself if ℓ = 0)."""
        if self.length <= 0 or not h.any():
            return h
        grid = self._grid
        grid[:] = 0.0
        grid[self.inside] = h
        free = (grid <= 0).view(np.uint8)
        distance, nearest = cv2.distanceTransformWithLabels(free, cv2.DIST_L2, cv2.DIST_MASK_5,
                                                           labelType=cv2.DIST_LABEL_PIXEL)
        touching = free == 0
        depth_of = self._depth_of  # every label read below is a contact cell's, written here
        depth_of[nearest[touching]] = grid[touching]
        draped = depth_of[nearest]
        draped *= np.exp(distance * self._decay)
        np.maximum(draped, grid, out=draped)
        return draped[self.inside]
