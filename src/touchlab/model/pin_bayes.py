"""The paper's baseline: pin displacements classified by naive Bayes over an (r, θ) grid (Lepora 2015/2017).

Pins are detected as bright blobs (OpenCV ``SimpleBlobDetector``), matched to reference pins by
nearest neighbour, and each pin's (dx, dy) gets a smoothed histogram likelihood per class; the
prediction is the MAP class centre (or the posterior mean).
"""
from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import Any

import cv2
import numpy as np

from touchlab.errors import TouchlabError
from touchlab.model.base import EdgePoseModel
from touchlab.task import Task, builtin_task, task_of


class PinBayes(EdgePoseModel):
    """Histogram naive-Bayes classifier over pin displacements; ``fit`` then ``predict``."""

    def __init__(
        self,
        r_classes: int = 15,
        theta_classes: int = 18,
        bins: int = 10,
        smoothing: float = 1.0,
        estimate: str = "map",
        match_radius_px: float = 6.0,
        min_area_px: float = 4.0,
        max_area_px: float = 200.0,
        min_threshold: int = 40,
        threshold_step: int = 20,
        name: str = "pin_bayes",
        task: Mapping[str, Any] | Task | None = None,
    ) -> None:
        if task is not None and not task_of(task).same_targets(builtin_task("edge_2d")):
            raise TouchlabError(
                f"{name} classifies over the paper's (r, θ) grid and reads only task=edge_2d; "
                f"{task_of(task).describe()} needs a CNN: model=cnn_a, model=cnn_b or model=cnn_deep"
            )
        if estimate not in ("map", "mean"):
            raise TouchlabError(f"{name}: estimate must be 'map' or 'mean', got {estimate!r}")
        if min(r_classes, theta_classes, bins) < 1:
            raise TouchlabError(f"{name}: r_classes, theta_classes and bins must be ≥ 1")
        self.name = name
        self.r_classes, self.theta_classes, self.bins = int(r_classes), int(theta_classes), int(bins)
        self.smoothing, self.estimate, self.match_radius_px = float(smoothing), estimate, float(match_radius_px)
        self._blob = (float(min_area_px), float(max_area_px), float(min_threshold), float(threshold_step))
        self._detector = _blob_detector(*self._blob)
        self.reference: np.ndarray | None = None

    FITTED = ("reference", "r_edges", "theta_edges", "class_centres", "feature_low", "feature_width",
              "log_likelihood", "class_seen")

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        del state["_detector"]  # an OpenCV object does not pickle; rebuilt from its parameters
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._detector = _blob_detector(*self._blob)

    def state_dict(self) -> dict[str, np.ndarray]:
        """What ``fit`` learned, as arrays only (the constructor's arguments are the model config)."""
        if not hasattr(self, "log_likelihood"):
            raise TouchlabError(f"{self.name} is not fitted; call fit(images, labels) first")
        return {key: np.asarray(getattr(self, key)) for key in self.FITTED}

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        """Restore what :meth:`state_dict` returned (a model built from the same config)."""
        missing = [key for key in self.FITTED if key not in state]
        if missing:
            raise TouchlabError(f"{self.name}: the saved state lacks {', '.join(missing)}")
        for key in self.FITTED:
            setattr(self, key, np.asarray(state[key]))

    def detect_pins(self, image: np.ndarray) -> np.ndarray:
        """Centres ``[P, 2]`` (x, y pixels) of the bright pins in one uint8 image."""
        keypoints = self._detector.detect(np.ascontiguousarray(image, dtype=np.uint8))
        return np.array([k.pt for k in keypoints], dtype=np.float64).reshape(-1, 2)

    def displacements(self, images: np.ndarray) -> np.ndarray:
        """Per image, each reference pin's (dx, dy) to its nearest detected pin: ``[N, 2P]``, NaN if unmatched."""
        if self.reference is None:
            raise TouchlabError(f"{self.name} has no reference pins; call fit() first")
        out = np.full((len(images), 2 * len(self.reference)), np.nan)
        for i, image in enumerate(images):
            pins = self.detect_pins(image)
            if len(pins) == 0:
                continue
            d2 = ((self.reference[:, None, :] - pins[None, :, :]) ** 2).sum(-1)
            nearest = d2.argmin(1)
            ok = d2[np.arange(len(self.reference)), nearest] <= self.match_radius_px**2
            delta = pins[nearest] - self.reference
            delta[~ok] = np.nan
            out[i] = delta.reshape(-1)
        return out

    def fit(self, images: np.ndarray, labels: np.ndarray, reference: np.ndarray | None = None) -> "PinBayes":
        """Learn the likelihoods from uint8 images ``[N, H, W]`` and labels ``[N, 2]`` (r_mm, theta_deg).

        ``reference`` is the no-contact image whose pins are matched against; by default the first image.
        """
        images, labels = _check_images(self.name, images), np.asarray(labels, dtype=np.float64)
        if labels.shape != (len(images), 2):
            raise TouchlabError(f"{self.name}: labels must be [N, 2] (r_mm, theta_deg) for {len(images)} images, got {labels.shape}")
        self.reference = self.detect_pins(images[0] if reference is None else reference)
        if len(self.reference) == 0:
            raise TouchlabError(f"{self.name}: no pins detected in the reference image; check the blob thresholds")
        features = self.displacements(images)
        self.r_edges = np.linspace(labels[:, 0].min(), labels[:, 0].max(), self.r_classes + 1)
        self.theta_edges = np.linspace(labels[:, 1].min(), labels[:, 1].max(), self.theta_classes + 1)
        r_centres, theta_centres = _centres(self.r_edges), _centres(self.theta_edges)
        self.class_centres = np.stack(np.meshgrid(r_centres, theta_centres, indexing="ij"), -1).reshape(-1, 2)
        classes = self._class_of(labels)
        with warnings.catch_warnings():  # a pin never matched has an all-NaN column
            warnings.simplefilter("ignore", RuntimeWarning)
            low, high = np.nanpercentile(features, 1, axis=0), np.nanpercentile(features, 99, axis=0)
        low, high = np.nan_to_num(low), np.nan_to_num(high)
        high = np.maximum(high, low + 1e-6)
        self.feature_low, self.feature_width = low, (high - low) / self.bins
        binned = self._bin(features)
        n_classes, n_features = len(self.class_centres), features.shape[1]
        counts = np.zeros((n_classes, n_features, self.bins))
        rows, cols = np.nonzero(binned >= 0)
        np.add.at(counts, (classes[rows], cols, binned[rows, cols]), 1.0)
        smoothed = counts + self.smoothing
        self.log_likelihood = np.log(smoothed / smoothed.sum(-1, keepdims=True))
        self.class_seen = np.bincount(classes, minlength=n_classes) > 0
        return self

    def predict(self, images: np.ndarray) -> np.ndarray:
        """(r_mm, theta_deg) ``[N, 2]``: the MAP class centre, or the posterior mean if ``estimate='mean'``."""
        if not hasattr(self, "log_likelihood"):
            raise TouchlabError(f"{self.name} is not fitted; call fit(images, labels) first")
        images = _check_images(self.name, images)
        binned = self._bin(self.displacements(images))
        n_features = binned.shape[1]
        log_post = np.zeros((len(images), len(self.class_centres)))
        for f in range(n_features):
            seen = binned[:, f] >= 0
            log_post[seen] += self.log_likelihood[:, f, binned[seen, f]].T
        log_post[:, ~self.class_seen] = -np.inf
        if self.estimate == "map":
            return self.class_centres[log_post.argmax(1)].copy()
        post = np.exp(log_post - log_post.max(1, keepdims=True))
        post /= post.sum(1, keepdims=True)
        return post @ self.class_centres

    def _class_of(self, labels: np.ndarray) -> np.ndarray:
        r = np.clip(np.searchsorted(self.r_edges, labels[:, 0], side="right") - 1, 0, self.r_classes - 1)
        t = np.clip(np.searchsorted(self.theta_edges, labels[:, 1], side="right") - 1, 0, self.theta_classes - 1)
        return r * self.theta_classes + t

    def _bin(self, features: np.ndarray) -> np.ndarray:
        index = np.floor((features - self.feature_low) / self.feature_width)
        index = np.clip(np.nan_to_num(index, nan=-1.0), -1, self.bins - 1)
        index[~np.isfinite(features)] = -1
        index[np.isfinite(features) & (index < 0)] = 0
        return index.astype(np.int64)


def _blob_detector(min_area: float, max_area: float, min_threshold: float, step: float) -> cv2.SimpleBlobDetector:
    params = cv2.SimpleBlobDetector_Params()
    params.filterByColor, params.blobColor = True, 255
    params.filterByArea, params.minArea, params.maxArea = True, min_area, max_area
    params.filterByCircularity = params.filterByConvexity = params.filterByInertia = False
    params.minThreshold, params.maxThreshold, params.thresholdStep = min_threshold, 255.0, step
    params.minDistBetweenBlobs = 2.0
    return cv2.SimpleBlobDetector_create(params)


def _centres(edges: np.ndarray) -> np.ndarray:
    return 0.5 * (edges[:-1] + edges[1:])


def _check_images(name: str, images: np.ndarray) -> np.ndarray:
    images = np.asarray(images)
    if images.ndim == 2:
        images = images[None]
    if images.ndim != 3 or images.dtype != np.uint8 or len(images) == 0:
        raise TouchlabError(f"{name} expects uint8 images [N, H, W] with N ≥ 1, got {images.dtype} {images.shape}")
    return images

