"""touchlab's one pose convention: labels mean what they mean in the Bristol dataset layouts.

Every pose label (``pose_x … pose_Rz``) and shear label (``shear_x … shear_Rz``) a touchlab dataset
holds, simulated or imported, is in the frame and sign of the public Bristol TacTip datasets
(``tactile_data_shear``): the sensor's tool frame with z along the sensor axis into the object, x
and y across the pad; a tap's labelled pose is where its image is read; a shear perturbation
``s`` presses at the labelled pose **plus** ``s`` and slides to the labelled pose, so the sensor
moves by ``−s`` while in contact. ``pose_z`` is the depth of the pad's tip below the surface (mm),
``pose_x`` on an edge task the paper's radial offset r (+ off the object), ``pose_Rz`` its angle θ.

The simulator's own frame (``touchlab.pose.Pose``: z up the sensor axis; sensor +y drawn at the
image's top) differs from it in the signs of ``SIM_SIGNS``: the Bristol frame is the sim's turned
half a turn about x (y and z reversed), its angles turning the surface under the sensor. The tilt
signs are measured on the real data (docs/conventions.md, ``scripts/measure_convention.py``): a
real +Rx tap presses the image's top half, where the sim's +roll pressed its bottom half, and +Ry
presses the right half in both. The shear's sense (press at pose + shear) is the Bristol
collection's procedure; its x and y signs (``SHEAR_SIGNS``) are measured too: with them the pins answer
a shear as the real skin's do. Every place a label becomes a simulated motion goes through
:func:`sim_tilt`, :func:`sim_along_edge` and :func:`sim_shear_offset`, and nowhere else.
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np

#: The convention's version, stored as the ``pose_convention`` attribute of every dataset written.
VERSION = 3
#: Sign of the sim's motion per unit of each label component (sim work frame: z up, roll about x, ...).
SIM_SIGNS = {"x": 1.0, "y": -1.0, "z": -1.0, "Rx": -1.0, "Ry": 1.0, "Rz": 1.0}
#: Sign of the sim's shear motion per unit of each shear label. The tilts' signs put the Bristol frame at the
#: sim's turned half a turn about y (x and z reversed), so a shear along x or y moves the sim the other way
#: from what SIM_SIGNS' x and y (kept for the edge tasks' r and along-edge labels) would give; measured: the
#: pins' response to shear_x and shear_y then matches the real skin's (docs/conventions.md).
SHEAR_SIGNS = {**SIM_SIGNS, "x": -1.0, "y": 1.0}
#: Columns whose stored sign changed when datasets collected before ``VERSION`` 2 are read: those
#: datasets stored the sim's own roll, along-edge y and shear offset (``upgrade_labels``).
FLIPPED_BEFORE_V2 = ("roll_deg", "pose_Rx", "pose_y", "shear_x", "shear_Ry", "shear_Rz")
#: Columns whose stored sign changed at ``VERSION`` 3 (``SHEAR_SIGNS``): a version-2 dataset's shear_x and
#: shear_y moved the sim the other way from what they mean now.
FLIPPED_BEFORE_V3 = ("shear_x", "shear_y")
#: The columns each older version's datasets are negated in when read, by version.
FLIPPED_SINCE = {1: (FLIPPED_BEFORE_V2, FLIPPED_BEFORE_V3), 2: (FLIPPED_BEFORE_V3,)}


def sim_tilt(pose_rx: float, pose_ry: float) -> tuple[float, float]:
    """The sim sensor's (roll, pitch) in rad for the labels ``pose_Rx``, ``pose_Ry`` (rad)."""
    return SIM_SIGNS["Rx"] * pose_rx, SIM_SIGNS["Ry"] * pose_ry


def label_tilt(roll: float, pitch: float) -> tuple[float, float]:
    """The labels (``pose_Rx``, ``pose_Ry``, rad) of the sim's (roll, pitch): the inverse of :func:`sim_tilt`."""
    return SIM_SIGNS["Rx"] * roll, SIM_SIGNS["Ry"] * pitch


def sim_along_edge(pose_y: float) -> float:
    """The sim's offset along the edge's tangent (m) for the label ``pose_y`` (m)."""
    return SIM_SIGNS["y"] * pose_y


def sim_shear_offset(shear: Mapping[str, float]) -> dict[str, float]:
    """The offset (edge frame: x along the normal, y along the tangent; mm / deg, z up) the sim's tap
    presses at before sliding to the labelled pose, for the shear labels ``shear`` (mm / deg).

    The tap (``touchlab.motion.tap.Tap``) presses at the labelled pose minus its offset and slides by
    the offset; the convention presses at the pose plus the shear, hence the leading minus.
    """
    return {name: -SHEAR_SIGNS[name.removeprefix("shear_")] * float(value) for name, value in shear.items()}


def upgrade_labels(labels: dict[str, np.ndarray], attrs: Mapping[str, object]) -> dict[str, np.ndarray]:
    """``labels`` of a dataset in this convention: a collected dataset (a ``sensor`` attribute, not imported)
    of an older ``pose_convention`` (none: version 1) stored some columns with the other sign
    (``FLIPPED_SINCE``); those columns are negated, once per version step that flipped them."""
    if "source" in attrs or "sensor" not in attrs:
        return labels
    flips: dict[str, int] = {}
    for columns in FLIPPED_SINCE.get(int(attrs.get("pose_convention", 1)), ()):
        for name in columns:
            flips[name] = flips.get(name, 0) + 1
    return {name: -column if flips.get(name, 0) % 2 and column.dtype.kind == "f" else column
            for name, column in labels.items()}
