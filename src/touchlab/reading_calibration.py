"""Calibration by reading: fit the simulator's rig constants from how a sim-trained model misreads labelled real taps.

A model trained on simulated ``surface_3d`` taps reads the labelled real taps; the systematic part of its
error says how the real rig differs from the simulated one, in two constants of ``tactip_sim``:

* the tilt it reads is the true tilt turned in the (Rx, Ry) plane (the complex fit pred = A·true + c, with
  t = Rx + i·Ry): the real camera is turned about the sensor axis against the sim's. Turning the sim's image
  by α (``image_rotation_deg``, sensor +x towards +y) turns the press direction p = Ry + i·Rx by α
  (docs/conventions.md: +Rx presses the image's top, +Ry its right), i.e. t = i·conj(p) by −α; a reading
  turned by φ is fixed by α ← α − φ;
* the depth it reads is off by e on average: the real skin at label z looks like the sim at z + e, so the
  rig's depth zero lies e off the sim's and ``depth_offset_mm`` d ← d − e makes the sim at z press as it
  did at z + e (``skin_give`` g scales the press, (1 − g)·(z − d), and is left as it is).

Neither uses the slopes of the read depth and tilt on the true ones: a model unsure of a reading shrinks
it towards the training set's mean, so a slope below one is no evidence of a rig difference; a turn is
not changed by shrinking, and the mean error of taps spread as the training set's is not either.

Each round trains a new sim model with the updated constants and reads the labelled taps again; the round
whose model reads them best is kept (a round's reading can overshoot: the fit is of a trained model, not of
the rig alone). Only those taps' labels are used (the sim-to-real budget of issue 28).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from touchlab.errors import TouchlabError

KEYS = ("image_rotation_deg", "depth_offset_mm")  # the tactip_sim keys a reading calibrates
LIMITS = {"image_rotation_deg": (-90.0, 90.0), "depth_offset_mm": (-3.0, 3.0)}
TARGETS = ("z", "Rx", "Ry")  # the task's targets a reading needs (surface_3d: mm, deg, deg)


@dataclass(frozen=True)
class Reading:
    """The systematic part of a sim model's reading of labelled real taps (pred against true)."""

    turn_deg: float  # the read tilt is the true tilt turned by this in the (Rx, Ry) plane
    tilt_gain: float  # |A|: the read tilt's size over the true one's
    depth_error_mm: float  # the mean of pred z − true z
    depth_gain: float  # b of the fit pred z = a + b·z (a record: shrinking lowers it, see the module)
    taps: int
    mae: dict[str, float]  # the mean absolute error per target (z, Rx, Ry) on the labelled taps

    def as_dict(self) -> dict[str, object]:
        return asdict(self)

    def score(self, base: "Reading") -> float:
        """The mean over targets of this reading's MAE over ``base``'s: below 1, the labelled taps read better."""
        return float(np.mean([self.mae[key] / max(base.mae[key], 1e-12) for key in TARGETS]))


def read(true: np.ndarray, pred: np.ndarray, targets: tuple[str, ...]) -> Reading:
    """The reading of ``pred`` against ``true`` (``[taps, targets]`` in the task's units, ``targets`` their
    keys): refused unless the task has z, Rx and Ry and the labels vary enough to fit."""
    missing = [key for key in TARGETS if key not in targets]
    if missing:
        raise TouchlabError(f"a reading calibration needs a task with targets {', '.join(TARGETS)} (surface_3d); "
                            f"this one has {', '.join(targets)}")
    true, pred = np.asarray(true, dtype=float), np.asarray(pred, dtype=float)
    z, rx, ry = (targets.index(key) for key in TARGETS)
    if len(true) < 10 or np.std(true[:, z]) <= 0 or np.std(np.hypot(true[:, rx], true[:, ry])) <= 0:
        raise TouchlabError(f"a reading calibration needs at least 10 labelled taps with varied depth and tilt, "
                            f"got {len(true)}")
    depth = np.linalg.lstsq(np.column_stack([np.ones(len(true)), true[:, z]]), pred[:, z], rcond=None)[0]
    t_true = true[:, rx] + 1j * true[:, ry]
    t_pred = pred[:, rx] + 1j * pred[:, ry]
    design = np.column_stack([t_true, np.ones(len(true))])
    gain = np.linalg.lstsq(design, t_pred, rcond=None)[0][0]
    return Reading(turn_deg=math.degrees(float(np.angle(gain))), tilt_gain=float(abs(gain)),
                   depth_error_mm=float(np.mean(pred[:, z] - true[:, z])), depth_gain=float(depth[1]), taps=len(true),
                   mae={key: float(np.mean(np.abs(pred[:, j] - true[:, j]))) for key, j in zip(TARGETS, (z, rx, ry))})


MIN_GAIN = 0.05  # a read depth or tilt growing less than this per unit of the true one carries no map to undo


def updated(constants: dict[str, float], reading: Reading) -> tuple[dict[str, float], list[str]]:
    """The rig constants (``KEYS``) that undo ``reading``'s systematic error, from those it was read with,
    each clipped to ``LIMITS``, and a note for each part left as it was because the model hardly reads that
    target (its gain below ``MIN_GAIN``: a turn or a depth map of noise is no measurement)."""
    new, notes = dict(constants), []
    if reading.tilt_gain >= MIN_GAIN:
        new["image_rotation_deg"] = constants["image_rotation_deg"] - reading.turn_deg
    else:
        notes.append(f"the tilt read grows by {reading.tilt_gain:.3f} per unit of true tilt: image_rotation_deg kept")
    if reading.depth_gain >= MIN_GAIN:
        new["depth_offset_mm"] = constants["depth_offset_mm"] - reading.depth_error_mm
    else:
        notes.append(f"the depth read grows by {reading.depth_gain:.3f} mm per mm of true depth: depth_offset_mm kept")
    return {key: float(np.clip(value, *LIMITS[key])) for key, value in new.items()}, notes
