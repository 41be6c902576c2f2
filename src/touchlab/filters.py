"""Kalman filters over what perception reads: the edge pose along a contour (:class:`EdgeFilter`: state (r, θ,
curvature), the follow step as its motion model) and the 3-D servo's pose components (:class:`PoseFilter`).

Each contact measures r and θ with noise (and, for an ensemble, a known spread); between contacts
the sensor moves by a known action. The filter predicts where the edge will be after the move and
blends that with the next measurement, so one wild prediction moves the estimate only partly, and
the curvature it carries anticipates how θ turns along a curved contour. Units are SI: metres,
radians, 1/m.

:class:`PoseFilter` fuses successive pose estimates (:class:`~touchlab.perception.base.PoseEstimate`) one
component at a time
(``pose_z``, ``pose_Rx`` …): each estimate's σ (a Gaussian head's) weighs it against the filter's prediction,
which is the last fused pose plus the sensor's known move, less certain by a process noise.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from touchlab.errors import TouchlabError
from touchlab.perception.base import PoseEstimate
from touchlab.pose import wrap_angle

_H = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


@dataclass(frozen=True)
class FilterNoise:
    """Standard deviations: of one measurement (r m, θ rad) and of the per-step change the model misses
    (r m, θ rad, curvature 1/m); ``initial_curvature`` bounds the curvature before any evidence (1/m)."""

    measure_r: float = 0.5e-3
    measure_theta: float = np.radians(5.0)
    process_r: float = 0.3e-3
    process_theta: float = np.radians(2.0)
    process_curvature: float = 5.0
    initial_curvature: float = 30.0

    def __post_init__(self) -> None:
        for key, value in vars(self).items():
            if not np.isfinite(value) or value <= 0:
                raise TouchlabError(f"filter noise {key}={value!r} must be a positive number")


class EdgeFilter:
    """Kalman filter on x = (r, θ, κ) with the follow step as a known input.

    After a move of Δr along the normal, a turn Δθ and a step Δe along the tangent, a contour of
    curvature κ (positive where it bends away from the direction of travel, as a convex outline
    traversed counter-clockwise) gives r' ≈ r + Δr + κΔe²/2 and θ' ≈ θ + Δθ − κΔe.
    """

    def __init__(self, noise: FilterNoise | None = None) -> None:
        self.noise = noise or FilterNoise()
        self.x: np.ndarray | None = None
        self.P = np.zeros((3, 3))

    @property
    def started(self) -> bool:
        return self.x is not None

    def reset(self) -> None:
        self.x, self.P = None, np.zeros((3, 3))

    def measurement_cov(self, r_spread: float = 0.0, theta_spread: float = 0.0) -> np.ndarray:
        """Measurement covariance: the base noise plus the ensemble's spread (an uncertain reading weighs less)."""
        n = self.noise
        return np.diag([n.measure_r ** 2 + r_spread ** 2, n.measure_theta ** 2 + theta_spread ** 2])

    def start(self, r: float, theta: float, r_spread: float = 0.0, theta_spread: float = 0.0) -> None:
        """Initialise on the first measurement, curvature unknown (zero, wide)."""
        self.x = np.array([r, theta, 0.0])
        self.P = np.zeros((3, 3))
        self.P[:2, :2] = self.measurement_cov(r_spread, theta_spread)
        self.P[2, 2] = self.noise.initial_curvature ** 2

    def predict(self, dr: float, dtheta: float, de: float) -> None:
        """Propagate the state through one move (Δr, Δθ, Δe) taken in the filter's own edge frame."""
        self._need_start()
        F = np.array([[1.0, 0.0, de * de / 2], [0.0, 1.0, -de], [0.0, 0.0, 1.0]])
        n = self.noise
        self.x = F @ self.x + np.array([dr, dtheta, 0.0])
        self.x[1] = wrap_angle(self.x[1])
        self.P = F @ self.P @ F.T + np.diag([n.process_r ** 2, n.process_theta ** 2, n.process_curvature ** 2])

    def innovation(self, r: float, theta: float, r_spread: float = 0.0,
                   theta_spread: float = 0.0) -> tuple[np.ndarray, np.ndarray, float]:
        """The measurement minus the prediction, its covariance and the normalised squared distance (χ², 2 dof)."""
        self._need_start()
        y = np.array([r - self.x[0], wrap_angle(theta - self.x[1])])
        S = _H @ self.P @ _H.T + self.measurement_cov(r_spread, theta_spread)
        return y, S, float(y @ np.linalg.solve(S, y))

    def update(self, r: float, theta: float, r_spread: float = 0.0, theta_spread: float = 0.0) -> float:
        """Blend in one measurement; returns its normalised innovation squared (how surprising it was)."""
        y, S, nis = self.innovation(r, theta, r_spread, theta_spread)
        K = self.P @ _H.T @ np.linalg.inv(S)
        self.x = self.x + K @ y
        self.x[1] = wrap_angle(self.x[1])
        self.P = (np.eye(3) - K @ _H) @ self.P
        return nis

    def inflate(self, factor: float) -> None:
        """Widen the r, θ uncertainty (after a surprise: the contour may have changed under the model)."""
        self.P[:2, :2] *= factor

    @property
    def r(self) -> float:
        self._need_start()
        return float(self.x[0])

    @property
    def theta(self) -> float:
        self._need_start()
        return float(self.x[1])

    @property
    def curvature(self) -> float:
        self._need_start()
        return float(self.x[2])

    def _need_start(self) -> None:
        if self.x is None:
            raise TouchlabError("EdgeFilter used before its first measurement: call start(r, theta) first")


@dataclass(frozen=True)
class PoseNoise:
    """Standard deviations of the :class:`PoseFilter`, SI: the per-update change of a length (m) or angle (rad)
    component that the known move does not explain; the move's own error as a fraction of its size
    (``move_fraction``); and the σ taken for an estimate that reports none (``measure_m``, ``measure_rad``)."""

    process_m: float = 0.1e-3
    process_rad: float = math.radians(0.5)
    move_fraction: float = 0.1
    measure_m: float = 0.5e-3
    measure_rad: float = math.radians(2.0)

    def __post_init__(self) -> None:
        for key, value in vars(self).items():
            positive = key.startswith("measure")
            if not math.isfinite(value) or value < 0 or (positive and value == 0):
                kind = "positive" if positive else "non-negative"
                raise TouchlabError(f"pose filter noise {key}={value!r} must be a {kind} number (SI: m, rad)")

    def process(self, column: str, moved: float) -> float:
        """The variance a component gains in one update, after the sensor moved it by ``moved`` (m or rad)."""
        step = self.process_rad if is_angle(column) else self.process_m
        return step ** 2 + (self.move_fraction * moved) ** 2

    def measurement(self, column: str, sigma: float) -> float:
        """The variance of an estimate's component: its σ², or the default σ² when it reports none (σ = 0)."""
        if sigma > 0:
            return sigma ** 2
        return (self.measure_rad if is_angle(column) else self.measure_m) ** 2


class PoseFilter:
    """A Bayesian fusion of successive pose estimates, one Kalman filter per component (they are measured and
    moved independently), in the estimates' SI units.

    ``update(estimate, moved_by)`` first predicts: the last fused value plus ``moved_by[column]`` (how the
    sensor's move since the last estimate changed that component of the relative pose, e.g. the servo's
    correction), its variance grown by :meth:`PoseNoise.process`; then fuses the estimate by inverse variance.
    A component seen for the first time starts at its estimate. Angles (``*_R*``) are fused as angles (wrapped).
    """

    def __init__(self, noise: PoseNoise | None = None) -> None:
        self.noise = noise or PoseNoise()
        self.mean: dict[str, float] = {}
        self.var: dict[str, float] = {}

    def reset(self) -> None:
        """Forget every component (a new contact sequence)."""
        self.mean, self.var = {}, {}

    def predict(self, moved_by: Mapping[str, float] | None = None) -> None:
        """Carry every component through the sensor's move: shifted by ``moved_by`` and less certain (a move of
        a component the filter does not hold, such as the step along a surface, changes nothing here)."""
        moved_by = moved_by or {}
        for column in self.mean:
            moved = float(moved_by.get(column, 0.0))
            self.mean[column] = self._wrapped(column, self.mean[column] + moved)
            self.var[column] += self.noise.process(column, moved)

    def update(self, estimate: PoseEstimate, moved_by: Mapping[str, float] | None = None) -> PoseEstimate:
        """Predict through ``moved_by``, fuse ``estimate`` and return the fused pose with its σ per component."""
        if self.mean:
            self.predict(moved_by)
        for column, value in estimate.values.items():
            measured = self.noise.measurement(column, estimate.sigma(column))
            if column not in self.mean:
                self.mean[column], self.var[column] = float(value), measured
                continue
            gap = float(value) - self.mean[column]
            gain = self.var[column] / (self.var[column] + measured)
            if is_angle(column):
                gap = float(wrap_angle(gap))
            self.mean[column] = self._wrapped(column, self.mean[column] + gain * gap)
            self.var[column] *= 1.0 - gain
        return self.estimate

    @property
    def estimate(self) -> PoseEstimate:
        """The fused pose: every component's mean and standard deviation."""
        return PoseEstimate(dict(self.mean), {c: math.sqrt(v) for c, v in self.var.items()})

    @staticmethod
    def _wrapped(column: str, value: float) -> float:
        return float(wrap_angle(value)) if is_angle(column) else value


def is_angle(column: str) -> bool:
    """Whether a label column is an angle (rad): ``pose_Rx``, ``shear_Rz`` …, not ``pose_z``, ``shear_x``."""
    return column.partition("_")[2].startswith("R")
