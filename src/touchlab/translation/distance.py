"""How far two sets of tactile images are apart, pair by pair: what a translator should shrink.

``grey_distance`` is the mean absolute difference of grey levels (0..255); ``pin_iou`` the overlap of the
bright pin pixels (above ``threshold``) of each pair, intersection over union, averaged over the pairs.
"""
from __future__ import annotations

import numpy as np

PIN_THRESHOLD = 128  # grey level above which a pixel is part of a pin


def grey_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Mean absolute grey-level difference of two equally shaped uint8 image stacks."""
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        raise ValueError(f"image stacks of shapes {a.shape} and {b.shape} cannot be compared")
    return float(np.abs(a.astype(np.int16) - b.astype(np.int16)).mean())


def pin_iou(a: np.ndarray, b: np.ndarray, threshold: int = PIN_THRESHOLD) -> float:
    """Mean over the pairs ``[N, H, W]`` of the IoU of their pin pixels (a pair with none counts 1)."""
    pins_a, pins_b = np.asarray(a) > threshold, np.asarray(b) > threshold
    axes = tuple(range(1, pins_a.ndim))
    union = (pins_a | pins_b).sum(axis=axes)
    both = (pins_a & pins_b).sum(axis=axes)
    return float(np.where(union > 0, both / np.maximum(union, 1), 1.0).mean())
