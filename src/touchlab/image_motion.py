"""Which way a tap moves a tactile image: where it presses, how far its pins shift and turn.

Measures that need no pin correspondence, so a simulated and a real TacTip (whose pin layouts
differ) can be compared on them: the centroid of the change from the rest image (the side of the
pad a tilt presses), the move of the pins' bright pixels inside the pad's central disc (a shear's
pin shift) and the turn about the image centre that best matches the rest image to it (its spin). Image coordinates: (column,
row) in pixels, row increasing downwards; a positive ``spin`` turns clockwise as the image is shown.
The pose convention (touchlab.convention) was measured with them (``scripts/measure_convention.py``).
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

DISC = 0.35  # radius of the central disc shift and spin are measured in, as a fraction of the image's width
SPIN_RANGE = np.radians(10.0)
SPIN_ANGLES = np.linspace(-SPIN_RANGE, SPIN_RANGE, 81)  # 0.25° steps


@dataclass(frozen=True)
class ImageMotion:
    """One image's change from rest: ``press`` (column, row) centroid of |image − rest| from the image
    centre, ``shift`` (column, row) move of the pins in the central disc, ``spin`` their turn (rad)."""

    press: np.ndarray
    shift: np.ndarray
    spin: float


def _grid(shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    rows, cols = shape
    r, c = np.mgrid[:rows, :cols].astype(np.float64)
    return c - (cols - 1) / 2.0, r - (rows - 1) / 2.0


def _smooth(image: np.ndarray) -> np.ndarray:
    return cv2.GaussianBlur(np.asarray(image, dtype=np.uint8), (5, 5), 1.5)


def _bright_centroid(image: np.ndarray, disc: np.ndarray, dx: np.ndarray, dy: np.ndarray) -> np.ndarray:
    weight = image.astype(np.float64) * disc
    total = weight.sum()
    return np.zeros(2) if total == 0 else np.array([(weight * dx).sum(), (weight * dy).sum()]) / total


def _turn(image: np.ndarray, angle: float) -> np.ndarray:
    rows, cols = image.shape
    matrix = cv2.getRotationMatrix2D(((cols - 1) / 2.0, (rows - 1) / 2.0), -np.degrees(angle), 1.0)
    return cv2.warpAffine(image, matrix, (cols, rows), flags=cv2.INTER_LINEAR)


def image_motion(image: np.ndarray, rest: np.ndarray) -> ImageMotion:
    """The change of ``image`` from ``rest`` (both 2-D grey uint8 of one shape).

    ``shift`` is the move of the bright (pin) pixels' centroid within the central disc; ``spin`` the
    turn of ``rest`` about the centre (within ±``SPIN_RANGE``) that best matches ``image`` in the disc.
    Neither tracks single pins, which alias on a lattice once a shift nears half the pin spacing.
    """
    if image.shape != rest.shape or image.ndim != 2:
        raise ValueError(f"image {image.shape} and rest {rest.shape} must be 2-D images of one shape")
    dx, dy = _grid(image.shape)
    change = np.abs(image.astype(np.float64) - rest.astype(np.float64))
    total = change.sum()
    press = np.zeros(2) if total == 0 else np.array([(change * dx).sum(), (change * dy).sum()]) / total
    radius2 = dx**2 + dy**2
    disc = radius2 < (DISC * image.shape[1]) ** 2
    shift = _bright_centroid(image, disc, dx, dy) - _bright_centroid(rest, disc, dx, dy)
    smooth_image, smooth_rest = _smooth(image).astype(np.float64), _smooth(rest)
    scores = [float((smooth_image * _turn(smooth_rest, a))[disc].sum()) for a in SPIN_ANGLES]
    return ImageMotion(press, shift, float(SPIN_ANGLES[int(np.argmax(scores))]))


def motions(images: np.ndarray, rest: np.ndarray) -> dict[str, np.ndarray]:
    """:func:`image_motion` of each of ``images`` ([N, H, W]) as columns: press_col, press_row,
    shift_col, shift_row, spin."""
    measured = [image_motion(image, rest) for image in images]
    return {"press_col": np.array([m.press[0] for m in measured]),
            "press_row": np.array([m.press[1] for m in measured]),
            "shift_col": np.array([m.shift[0] for m in measured]),
            "shift_row": np.array([m.shift[1] for m in measured]),
            "spin": np.array([m.spin for m in measured])}


def slopes(measures: dict[str, np.ndarray], labels: dict[str, np.ndarray]) -> dict[str, dict[str, float]]:
    """Least-squares slope of every measure on every label column (all fitted together, with an
    intercept): ``slopes[label][measure]`` per unit of the label."""
    names = list(labels)
    design = np.column_stack([np.asarray(labels[n], dtype=np.float64) for n in names] + [np.ones(len(labels[names[0]]))])
    out: dict[str, dict[str, float]] = {n: {} for n in names}
    for measure, values in measures.items():
        coef = np.linalg.lstsq(design, values, rcond=None)[0]
        for name, value in zip(names, coef):
            out[name][measure] = float(value)
    return out
