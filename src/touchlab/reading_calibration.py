"""Calibration by reading: fit the simulator's rig constants from how a sim-trained model misreads labelled real taps.

A model trained on simulated ``surface_3d`` taps reads the labelled real taps; the systematic part of its
error says how the real rig differs from the simulated one, in three constants of ``tactip_sim``:

* the tilt it reads is the true tilt turned in the (Rx, Ry) plane (the complex fit pred = A·true + c, with
  t = Rx + i·Ry): the real camera is turned about the sensor axis against the sim's. Turning the sim's image
  by α (``image_rotation_deg``, sensor +x towards +y) turns the press direction p = Ry + i·Rx by α
  (docs/conventions.md: +Rx presses the image's top, +Ry its right), i.e. t = i·conj(p) by −α; a reading
  turned by φ is fixed by α ← α − φ;
* the depth it reads is a + b·z: the real skin at label z looks like the sim at depth b·z + a. The sim's
  effective depth is (1 − g)·(z − d) (``skin_give`` g, ``depth_offset_mm`` d), so g ← 1 − (1 − g)·b and
  d ← (d − a)/b make the sim at z look like the sim at b·z + a did.

Each round trains a new sim model with the updated constants and reads the labelled taps again; only those
taps' labels are used (the sim-to-real budget of issue 28).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from touchlab.errors import TouchlabError

KEYS = ("image_rotation_deg", "skin_give", "depth_offset_mm")  # the tactip_sim keys a reading calibrates
LIMITS = {"image_rotation_deg": (-90.0, 90.0), "skin_give": (0.0, 0.9), "depth_offset_mm": (-3.0, 3.0)}
TARGETS = ("z", "Rx", "Ry")  # the task's targets a reading needs (surface_3d: mm, deg, deg)


@dataclass(frozen=True)
class Reading:
    """The systematic part of a sim model's reading of labelled real taps (pred against true)."""

    turn_deg: float  # the read tilt is the true tilt turned by this in the (Rx, Ry) plane
    tilt_gain: float  # |A|: the read tilt's size over the true one's
    depth_gain: float  # b of pred z = a + b·z
    depth_offset_mm: float  # a
    taps: int

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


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
                   depth_gain=float(depth[1]), depth_offset_mm=float(depth[0]), taps=len(true))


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
        new["skin_give"] = 1.0 - (1.0 - constants["skin_give"]) * reading.depth_gain
        new["depth_offset_mm"] = (constants["depth_offset_mm"] - reading.depth_offset_mm) / reading.depth_gain
    else:
        notes.append(f"the depth read grows by {reading.depth_gain:.3f} mm per mm of true depth: skin_give and "
                     "depth_offset_mm kept")
    return {key: float(np.clip(value, *LIMITS[key])) for key, value in new.items()}, notes
