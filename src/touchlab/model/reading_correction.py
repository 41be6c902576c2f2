"""A correction of a model's readings on a new sensor: a polynomial map from its predicted targets to the true
ones, fitted by ridge least squares on a few labelled taps of that sensor (e.g. 200 real taps read by a
sim-trained model), its degree chosen by k-fold cross-validation on those taps alone.

A model trained on one sensor often reads another with a bias that depends on the reading itself (a depth
read short, a tilt read at two thirds of its size, one target leaking into another). The correction learns
that map from the labelled taps and leaves the network as it is. Inputs are the readings standardised by
their mean and spread on the labelled taps; the terms are every monomial of them up to the degree.
"""
from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from touchlab.errors import TouchlabError

STATE_KEYS = ("correction_centre", "correction_scale", "correction_exponents", "correction_coefficients")


def monomials(targets: int, degree: int) -> np.ndarray:
    """Exponents ``[terms, targets]`` of every monomial of ``targets`` variables up to ``degree``, the constant first."""
    rows = [e for total in range(degree + 1)
            for e in itertools.product(range(total + 1), repeat=targets) if sum(e) == total]
    return np.array(rows, dtype=np.int64).reshape(-1, targets)


@dataclass(frozen=True)
class ReadingCorrection:
    """Corrected readings = terms(standardised readings) @ coefficients; arrays as :func:`fit_correction` gives them."""

    centre: np.ndarray        # [targets]: the readings' mean on the labelled taps
    scale: np.ndarray         # [targets]: their standard deviation there
    exponents: np.ndarray     # [terms, targets]
    coefficients: np.ndarray  # [terms, targets]

    @property
    def degree(self) -> int:
        """The highest total power of its terms."""
        return int(self.exponents.sum(axis=1).max())

    def terms(self, readings: np.ndarray) -> np.ndarray:
        """The polynomial terms ``[N, terms]`` of ``readings`` ``[N, targets]``."""
        u = (np.asarray(readings, dtype=np.float64) - self.centre) / self.scale
        return np.prod(u[:, None, :] ** self.exponents[None], axis=2)

    def __call__(self, readings: np.ndarray) -> np.ndarray:
        """The corrected readings ``[N, targets]``."""
        return self.terms(readings) @ self.coefficients

    def state(self) -> dict[str, np.ndarray]:
        """Its arrays by the names a model file keeps them under."""
        return dict(zip(STATE_KEYS, (self.centre, self.scale, self.exponents, self.coefficients)))

    @classmethod
    def from_state(cls, state: Mapping[str, object]) -> ReadingCorrection | None:
        """The correction a model's saved state holds, or None when it holds none."""
        if not any(key in state for key in STATE_KEYS):
            return None
        missing = [key for key in STATE_KEYS if key not in state]
        if missing:
            raise TouchlabError(f"the saved reading correction lacks {', '.join(missing)}")
        arrays = [np.asarray(state[key]) for key in STATE_KEYS]  # CPU tensors convert as arrays
        return cls(arrays[0].astype(np.float64), arrays[1].astype(np.float64), arrays[2].astype(np.int64),
                   arrays[3].astype(np.float64))


def fit_correction(readings: np.ndarray, truth: np.ndarray, degree: int, ridge: float = 1e-3) -> ReadingCorrection:
    """The degree-``degree`` correction taking ``readings`` to ``truth`` (both ``[N, targets]``) by ridge least
    squares (``ridge`` on every term but the constant, in standardised units)."""
    readings, truth = np.asarray(readings, dtype=np.float64), np.asarray(truth, dtype=np.float64)
    if readings.shape != truth.shape or readings.ndim != 2:
        raise TouchlabError(f"readings {readings.shape} and labels {truth.shape} must both be [taps, targets]")
    exponents = monomials(readings.shape[1], int(degree))
    if len(readings) < len(exponents):
        raise TouchlabError(f"a degree-{degree} correction of {readings.shape[1]} targets has {len(exponents)} terms, "
                            f"more than the {len(readings)} labelled readings; label more taps or lower the degree")
    centre = readings.mean(axis=0)
    scale = readings.std(axis=0)
    scale[scale <= 0] = 1.0
    blank = ReadingCorrection(centre, scale, exponents, np.zeros((len(exponents), readings.shape[1])))
    terms = blank.terms(readings)
    penalty = float(ridge) * len(readings) * np.eye(len(exponents))
    penalty[0, 0] = 0.0
    coefficients = np.linalg.solve(terms.T @ terms + penalty, terms.T @ truth)
    return ReadingCorrection(centre, scale, exponents, coefficients)


def normalised_error(predicted: np.ndarray, truth: np.ndarray, spread: np.ndarray) -> float:
    """Mean absolute error over targets, each target's in units of its ``spread``, so targets weigh the same."""
    return float(np.mean(np.abs(predicted - truth).mean(axis=0) / spread))


def cross_validated(readings: np.ndarray, truth: np.ndarray, degrees: Sequence[int], folds: int = 5,
                    ridge: float = 1e-3, seed: int = 0) -> dict[int, float]:
    """Each degree's held-out error (:func:`normalised_error`, mean over ``folds`` folds of the labelled taps);
    a degree with more terms than a fold's training readings is left out (too few taps to fit it)."""
    readings, truth = np.asarray(readings, dtype=np.float64), np.asarray(truth, dtype=np.float64)
    if not 2 <= int(folds) <= len(readings):
        raise TouchlabError(f"folds={folds}: cross-validation needs 2 to {len(readings)} folds of the labelled taps")
    spread = truth.std(axis=0)
    spread[spread <= 0] = 1.0
    order = np.random.default_rng(seed).permutation(len(readings))
    parts = np.array_split(order, int(folds))
    fitted_on = len(readings) - max(len(part) for part in parts)
    errors = {}
    for degree in degrees:
        if len(monomials(readings.shape[1], int(degree))) > fitted_on:
            continue
        held = []
        for k, part in enumerate(parts):
            rest = np.concatenate([p for j, p in enumerate(parts) if j != k])
            fitted = fit_correction(readings[rest], truth[rest], int(degree), ridge)
            held.append(normalised_error(fitted(readings[part]), truth[part], spread))
        errors[int(degree)] = float(np.mean(held))
    return errors
