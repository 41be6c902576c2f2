"""The paper's image preprocessing: crop to the pin region, grey, adaptive threshold, circular mask, resize.

One implementation shared by the real camera backend, by simulated full-size (640×480) images and
by the importer of published datasets (whose own parameter files use the Bristol keys ``bbox``,
``thresh`` and ``circle_mask_radius``: :meth:`Preprocess.from_bristol`).
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from touchlab.errors import TouchlabError

THRESHOLD_METHODS = {"gaussian": cv2.ADAPTIVE_THRESH_GAUSSIAN_C, "mean": cv2.ADAPTIVE_THRESH_MEAN_C}


@dataclass(frozen=True)
class Preprocess:
    """``crop`` = (x, y, width, height) in source pixels or None; ``size`` = (height, width) out.

    ``threshold_block`` > 0 applies OpenCV's adaptive threshold (``threshold_method`` "gaussian" or
    "mean", the Bristol tools' choice) with that (odd) block size and offset ``threshold_offset``,
    as TacTip pipelines do to make pins binary; ``circle_mask_radius`` > 0 then blacks out every
    pixel farther than that from the image centre. Both act on the image at ``work_size`` (height,
    width): None = the cropped source as it is (the Bristol order: crop, threshold, mask, resize),
    or ``size`` (resize first, as :meth:`from_config` does for a camera). The image is then resized
    to ``size``.
    """

    size: tuple[int, int] = (128, 128)
    crop: tuple[int, int, int, int] | None = None
    threshold_block: int = 0
    threshold_offset: float = -5.0
    threshold_method: str = "gaussian"
    circle_mask_radius: int = 0
    work_size: tuple[int, int] | None = None

    def __post_init__(self) -> None:
        if len(self.size) != 2 or min(self.size) < 1:
            raise TouchlabError(f"image_size={list(self.size)} must be two positive integers (height, width)")
        if self.crop is not None and (len(self.crop) != 4 or min(self.crop[:2]) < 0 or min(self.crop[2:]) < 1):
            raise TouchlabError(f"crop={list(self.crop)} must be [x, y, width, height] with x, y ≥ 0 and a positive size")
        if self.threshold_block and (self.threshold_block < 3 or self.threshold_block % 2 == 0):
            raise TouchlabError(f"threshold_block={self.threshold_block} must be 0 (off) or an odd number ≥ 3")
        if self.threshold_method not in THRESHOLD_METHODS:
            raise TouchlabError(f"threshold_method={self.threshold_method!r} must be one of {', '.join(THRESHOLD_METHODS)}")
        if self.circle_mask_radius < 0:
            raise TouchlabError(f"circle_mask_radius={self.circle_mask_radius} must be 0 (off) or a radius in pixels")
        if self.work_size is not None and (len(self.work_size) != 2 or min(self.work_size) < 1):
            raise TouchlabError(f"work_size={list(self.work_size)} must be two positive integers (height, width)")

    @classmethod
    def from_config(cls, size: Sequence[int], crop: Sequence[int] | None = None, threshold_block: int = 0,
                    threshold_offset: float = -5.0, circle_mask_radius: int = 0) -> "Preprocess":
        """A camera's preprocessing: crop, resize to ``size``, then threshold and mask at that size."""
        size_t = tuple(int(s) for s in size)
        return cls(size_t, None if crop is None else tuple(int(c) for c in crop), int(threshold_block),
                   float(threshold_offset), "gaussian", int(circle_mask_radius), size_t)

    @classmethod
    def from_bristol(cls, size: Sequence[int], params: Mapping[str, Any]) -> "Preprocess":
        """The Bristol tools' ``process_image`` keys (``bbox`` [x0, y0, x1, y1], ``thresh`` [block, offset],
        ``circle_mask_radius``, ``dims`` [width, height]) in their order, then a resize to ``size``."""
        bbox = params.get("bbox")
        crop = None
        if bbox is not None:
            x0, y0, x1, y1 = _ints("bbox", bbox, 4)
            crop = (x0, y0, x1 - x0, y1 - y0)
        thresh = params.get("thresh")
        block, offset = (0, -5.0) if thresh in (None, False) else _ints("thresh", thresh, 2)
        dims = params.get("dims")
        work = None if dims is None else tuple(reversed(_ints("dims", dims, 2)))
        radius = params.get("circle_mask_radius")
        return cls(tuple(int(s) for s in size), crop, block, float(offset), "mean",
                   0 if radius is None else int(radius), work)

    def __call__(self, frame: np.ndarray) -> np.ndarray:
        """A uint8 grey image of ``size`` from a BGR or grey frame of any size."""
        if frame.ndim == 3:
            frame = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
        if self.crop is not None:
            x, y, w, h = self.crop
            if y + h > frame.shape[0] or x + w > frame.shape[1]:
                raise TouchlabError(f"crop={list(self.crop)} lies outside the {frame.shape[1]}×{frame.shape[0]} frame")
            frame = frame[y:y + h, x:x + w]
        if self.work_size is not None:
            frame = _resize(frame, self.work_size)
        frame = np.ascontiguousarray(frame, dtype=np.uint8)
        if self.threshold_block:
            frame = cv2.adaptiveThreshold(frame, 255, THRESHOLD_METHODS[self.threshold_method], cv2.THRESH_BINARY,
                                          self.threshold_block, self.threshold_offset)
        if self.circle_mask_radius:
            frame = circle_mask(frame, self.circle_mask_radius)
        return _resize(frame, self.size)


def _resize(frame: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    height, width = size
    if frame.shape[:2] == (height, width):
        return frame
    return cv2.resize(frame, (width, height), interpolation=cv2.INTER_AREA)


def _ints(key: str, value: Any, n: int) -> tuple[int, ...]:
    try:
        values = tuple(int(v) for v in value)
    except (TypeError, ValueError):
        values = ()
    if len(values) != n:
        raise TouchlabError(f"{key}={value!r} must be a list of {n} integers")
    return values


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
