"""The paper's image preprocessing: crop to the pin region, grey, subsample to 128×128, optional threshold.

One implementation shared by the real camera backend and by simulated full-size (640×480) images.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from touchlab.errors import TouchlabError


@dataclass(frozen=True)
class Preprocess:
    """``crop`` = (x, y, width, height) in source pixels or None; ``size`` = (height, width) out.

    ``threshold_block`` > 0 applies OpenCV's adaptive Gaussian threshold with that (odd) block size
    and offset ``threshold_offset``, as TacTip pipelines do to make pins binary.
    """

    size: tuple[int, int] = (128, 128)
    crop: tuple[int, int, int, int] | None = None
    threshold_block: int = 0
    threshold_offset: float = -5.0

    @classmethod
    def from_config(cls, size: Sequence[int], crop: Sequence[int] | None = None, threshold_block: int = 0,
                    threshold_offset: float = -5.0) -> "Preprocess":
        size_t = tuple(int(s) for s in size)
        if len(size_t) != 2 or min(size_t) < 1:
            raise TouchlabError(f"image_size={list(size)} must be two positive integers (height, width)")
        crop_t = None
        if crop is not None:
            crop_t = tuple(int(c) for c in crop)
            if len(crop_t) != 4 or crop_t[0] < 0 or crop_t[1] < 0 or crop_t[2] < 1 or crop_t[3] < 1:
                raise TouchlabError(f"crop={list(crop)} must be [x, y, width, height] with x, y ≥ 0 and a positive size")
        block = int(threshold_block)
        if block and (block < 3 or block % 2 == 0):
            raise TouchlabError(f"threshold_block={block} must be 0 (off) or an odd number ≥ 3")
        return cls(size_t, crop_t, block, float(threshold_offset))

    def __call__(self, frame: np.ndarray) -> np.ndarray:
        """A uint8 grey image of ``size`` from a BGR or grey frame of any size."""
        if frame.ndim == 3:
            frame = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
        if self.crop is not None:
            x, y, w, h = self.crop
            if y + h > frame.shape[0] or x + w > frame.shape[1]:
                raise TouchlabError(f"crop={list(self.crop)} lies outside the {frame.shape[1]}×{frame.shape[0]} frame")
            frame = frame[y:y + h, x:x + w]
        height, width = self.size
        if frame.shape != (height, width):
            frame = cv2.resize(frame, (width, height), interpolation=cv2.INTER_AREA)
        frame = np.ascontiguousarray(frame, dtype=np.uint8)
        if self.threshold_block:
            frame = cv2.adaptiveThreshold(frame, 255, cv2.ADAPTIVE_THRESH_GAUSSIAN_C, cv2.THRESH_BINARY,
                                          self.threshold_block, self.threshold_offset)
        return frame


def circle_mask(image: np.ndarray, radius: float) -> np.ndarray:
    """A copy of ``image`` black further than ``radius`` pixels from its centre (the TacTip tip's outline)."""
    rows, cols = image.shape[:2]
    if not radius > 0:
        raise TouchlabError(f"circle_mask_radius={radius!r} must be a positive number of pixels")
    y, x = np.ogrid[:rows, :cols]
    outside = (x - (cols - 1) / 2) ** 2 + (y - (rows - 1) / 2) ** 2 > float(radius) ** 2
    masked = image.copy()
    masked[outside] = 0
    return masked
