"""Choosing a tap's frames: the window around its peak, the largest RMS pixel change (paper §III-C)."""
from __future__ import annotations

import math

import cv2
import numpy as np

from touchlab.errors import TouchlabError


def peak_frames(frames: np.ndarray, keep: int = 7, return_peak: bool = False):
    """The ``keep`` consecutive frames centred on the largest RMS pixel change from frame 0 (paper §III-C).

    The window is shifted to stay inside the sequence; ``return_peak`` also gives the peak's index.
    """
    frames = np.asarray(frames)
    if not 1 <= keep <= len(frames):
        raise TouchlabError(f"cannot keep {keep} frames of a {len(frames)}-frame sequence")
    peak = int(np.argmax([rms_change(frame, frames[0]) for frame in frames]))
    kept = frames[peak_window(peak, keep, len(frames))]
    return (kept, peak) if return_peak else kept


def peak_window(peak: int, keep: int, length: int) -> slice:
    """The ``keep`` indices centred on ``peak``, shifted to stay inside a ``length``-frame sequence."""
    start = int(np.clip(peak - keep // 2, 0, length - keep))
    return slice(start, start + keep)


def rms_change(frame: np.ndarray, first: np.ndarray) -> float:
    """RMS pixel change of ``frame`` from ``first``: how displaced a tap's frame is (paper §III-C)."""
    return cv2.norm(frame, first, cv2.NORM_L2) / math.sqrt(frame.size)
