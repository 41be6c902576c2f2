"""Distances between thresholded TacTip images whose pin layouts differ (the sim's against a real tip's).

A real TacTip and ``tactip_sim`` place their pins differently (concentric rings, a hexagonal lattice), so
their images cannot be compared pixel by pixel or pin by pin. Two comparisons that need no common layout:

* the *pin field*: each image's pins are the centroids of its bright blobs, tracked from the image set's
  own rest places (the mean places over its shallowest taps: a real set has no tap off the surface, so
  the sim's rest is taken the same way), and the displacements are smoothed onto one grid of image
  points, where two sets' fields at the same tap are compared (cosine and relative error, as
  :mod:`touchlab.calibration` compares marker fields);
* the *blurred image*: both images blurred to about the pin spacing (what is left is local brightness:
  the dots' size, the threshold, where pins crowd or part) and their mean absolute difference.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from scipy.spatial import cKDTree

from touchlab.calibration import cosine_similarity

BRIGHT = 127  # grey level above which a pixel belongs to a pin's blob
MIN_AREA_PX = 3  # blobs smaller than this are speckle, not pins
TRACK_SCALES = (3.0, 2.0, 1.0)  # smoothing widths (× the pin spacing) of the tracking passes, coarse to fine
MIN_SUPPORT = 0.5  # summed kernel weight below which a grid point has no pin near enough to say its field


def pin_centroids(image: np.ndarray, radius_px: float, min_area_px: int = MIN_AREA_PX) -> np.ndarray:
    """``(pins, 2)`` (column, row) brightness-weighted centroids of the bright blobs of a grey image whose
    centroid lies within ``radius_px`` of the image centre."""
    image = np.asarray(image)
    count, labels, stats, _ = cv2.connectedComponentsWithStats((image > BRIGHT).astype(np.uint8), connectivity=4)
    weight = np.where(labels > 0, image, 0).astype(np.float64).ravel()
    rows, cols = np.indices(image.shape)
    flat = labels.ravel()
    total = np.maximum(np.bincount(flat, weight, count), 1e-12)
    centres = np.column_stack([np.bincount(flat, weight * cols.ravel(), count) / total,
                               np.bincount(flat, weight * rows.ravel(), count) / total])
    keep = (np.arange(count) > 0) & (stats[:, cv2.CC_STAT_AREA] >= min_area_px)
    middle = (np.array(image.shape[::-1], dtype=float) - 1) / 2
    keep &= np.hypot(*(centres - middle).T) <= radius_px
    return centres[keep]


def pin_spacing(pins: np.ndarray) -> float:
    """The median distance (pixels) from a pin to its nearest neighbour."""
    if len(pins) < 2:
        return float("nan")
    return float(np.median(cKDTree(pins).query(pins, k=2)[0][:, 1]))


def smooth_field(points: np.ndarray, displacement: np.ndarray, at: np.ndarray,
                 sigma: float) -> tuple[np.ndarray, np.ndarray]:
    """The Gaussian-weighted (``sigma`` pixels) mean of the displacements found at ``points`` (NaN rows
    skipped), at each of ``at``: ``(len(at), 2)`` and the summed weight there (how much it rests on)."""
    found = ~np.isnan(displacement[:, 0])
    if not found.any():
        return np.zeros((len(at), 2)), np.zeros(len(at))
    d2 = ((at[:, None, :] - points[None, found, :]) ** 2).sum(-1)
    weight = np.exp(-d2 / (2 * sigma ** 2))
    support = weight.sum(1)
    return weight @ displacement[found] / np.maximum(support, 1e-12)[:, None], support


def track_pins(rest: np.ndarray, pins: np.ndarray, spacing: float,
               scales: Sequence[float] = TRACK_SCALES) -> np.ndarray:
    """Each rest pin's displacement to its pin among ``pins`` (``(rest, 2)`` pixels, NaN where none is found).

    A rest pin's pin is its mutual nearest neighbour within half a spacing of where the field found so far
    puts it; the field is re-smoothed after each pass at ``scales`` × the spacing, coarse to fine, so pins
    moved by up to about a spacing, in a region that moves together, are still found.
    """
    guess = np.zeros_like(rest, dtype=float)
    displacement = np.full(rest.shape, np.nan)
    if len(pins) == 0 or len(rest) == 0:
        return displacement
    tree = cKDTree(pins)
    for scale in scales:
        moved = rest + guess
        distance, nearest = tree.query(moved)
        back = cKDTree(moved).query(pins)[1]
        found = (distance < 0.5 * spacing) & (back[nearest] == np.arange(len(rest)))
        displacement = np.full(rest.shape, np.nan)
        displacement[found] = pins[nearest[found]] - rest[found]
        guess, _ = smooth_field(rest, displacement, rest, scale * spacing)
    return displacement


def rest_pins(images: Sequence[np.ndarray], radius_px: float) -> tuple[np.ndarray, float]:
    """The rest places of a set's pins (the first image's pins, each moved to its mean place over every image
    it is tracked in; those tracked in fewer than half are dropped) and their spacing."""
    seed = pin_centroids(images[0], radius_px)
    spacing = pin_spacing(seed)
    moves = np.stack([track_pins(seed, pin_centroids(image, radius_px), spacing) for image in images])
    seen = np.sum(~np.isnan(moves[:, :, 0]), axis=0)
    keep = seen >= max(1, len(images) / 2)
    mean = np.nanmean(moves[:, keep], axis=0)
    return seed[keep] + mean, spacing


def disc_grid(shape: tuple[int, int], radius_px: float, step_px: float) -> np.ndarray:
    """``(points, 2)`` (column, row) points ``step_px`` apart within ``radius_px`` of the image centre."""
    middle = (np.array(shape[::-1], dtype=float) - 1) / 2
    offsets = np.arange(-np.floor(radius_px / step_px), np.floor(radius_px / step_px) + 1) * step_px
    cols, rows = np.meshgrid(middle[0] + offsets, middle[1] + offsets)
    points = np.column_stack([cols.ravel(), rows.ravel()])
    return points[np.hypot(*(points - middle).T) <= radius_px]


@dataclass(frozen=True)
class ImageFeatures:
    """What a set of images is compared by: each tap's pin field on the grid ``(taps, points, 2)`` and where
    it has pins near enough ``(taps, points)``, the share of rest pins tracked per tap, the blurred images."""

    fields: np.ndarray
    support: np.ndarray
    tracked: np.ndarray
    blurred: np.ndarray


@dataclass(frozen=True)
class Distances:
    """Two image sets compared tap by tap: pin-field cosine and relative error, blurred-image distance."""

    cosine: np.ndarray  # per tap; NaN where neither field moved
    field_error: np.ndarray  # per tap ‖f − f_ref‖² / ‖f_ref‖² (NaN where the reference field is zero)
    image: np.ndarray  # per tap mean |blurred − blurred_ref| / 255 inside the disc
    pooled_field_error: float  # Σ‖f − f_ref‖² / Σ‖f_ref‖² over every tap: what the fit minimises

    @property
    def mean_cosine(self) -> float:
        return float(np.nanmean(self.cosine)) if np.any(~np.isnan(self.cosine)) else float("nan")

    @property
    def mean_image(self) -> float:
        return float(np.mean(self.image))


@dataclass(frozen=True)
class ImageComparison:
    """How two sets of same-sized grey images are compared: pins and pixels within ``radius_px`` of the
    centre, fields on a grid ``grid_step_px`` apart, images blurred with σ ``blur_px``, each set's rest
    from its taps ``rest`` (indices: the shallowest)."""

    radius_px: float
    grid_step_px: float
    blur_px: float
    rest: tuple[int, ...]

    def features(self, images: np.ndarray) -> ImageFeatures:
        """The pin fields, their support, the share of pins tracked and the blurred images of ``images`` (taps, H, W)."""
        images = np.asarray(images)
        rest, spacing = rest_pins([images[k] for k in self.rest], self.radius_px)
        grid = disc_grid(images.shape[1:3], self.radius_px, self.grid_step_px)
        fields, support, tracked = [], [], []
        for image in images:
            moves = track_pins(rest, pin_centroids(image, self.radius_px), spacing)
            field, weight = smooth_field(rest, moves, grid, spacing)
            fields.append(field)
            support.append(weight >= MIN_SUPPORT)
            tracked.append(float(np.mean(~np.isnan(moves[:, 0]))) if len(rest) else 0.0)
        return ImageFeatures(np.stack(fields), np.stack(support), np.array(tracked),
                             np.stack([self._blurred(image) for image in images]))

    def _blurred(self, image: np.ndarray) -> np.ndarray:
        image = np.asarray(image, dtype=np.float32)
        return cv2.GaussianBlur(image, (0, 0), self.blur_px) if self.blur_px > 0 else image

    def distances(self, reference: ImageFeatures, other: ImageFeatures) -> Distances:
        """``other`` against ``reference``, tap by tap: fields where both have pins near, images inside the disc."""
        shape = reference.blurred.shape[1:]
        middle = (np.array(shape[::-1], dtype=float) - 1) / 2
        rows, cols = np.indices(shape)
        disc = np.hypot(cols - middle[0], rows - middle[1]) <= self.radius_px
        cosine, error, image = [], [], []
        residual = total = 0.0
        for k in range(len(reference.fields)):
            both = reference.support[k] & other.support[k]
            ref, got = reference.fields[k][both], other.fields[k][both]
            cosine.append(cosine_similarity(ref, got))
            size = float(np.sum(ref ** 2))
            miss = float(np.sum((got - ref) ** 2))
            error.append(miss / size if size > 0 else float("nan"))
            residual, total = residual + miss, total + size
            image.append(float(np.mean(np.abs(other.blurred[k] - reference.blurred[k])[disc])) / 255.0)
        pooled = residual / total if total > 0 else float("nan")
        return Distances(np.array(cosine), np.array(error), np.array(image), pooled)
