"""The one pose convention (touchlab.convention): simulated and real +Rx / +Ry taps press the same side.

``REAL_PRESS`` is what ``scripts/measure_convention.py`` measures on the real TacTip's surface_3d
taps (docs/conventions.md): the image half the change from rest moves to per degree of each tilt.
The simulated taps must move the same way; ``test_the_real_data_shows_the_documented_directions``
checks the numbers against the real data itself where it is on disk (``pytest -m real_data``).
"""
from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pytest
from omegaconf import open_dict

from touchlab.config import compose
from touchlab.convention import SHEAR_SIGNS, VERSION, label_tilt, sim_shear_offset, sim_tilt, upgrade_labels
from touchlab.dataset import open_dataset
from touchlab.image_motion import image_motion, motions, slopes
from touchlab.jobs import collect as collect_job

# label → (measure, sign of its slope) on the real TacTip: +Rx presses the image's top, +Ry its right
REAL_PRESS = {"pose_Rx": ("press_row", -1.0), "pose_Ry": ("press_col", +1.0)}
# shear label → (measure, sign): on the real TacTip the change from rest moves against a shear (−0.97 and
# −0.92 px per mm of shear_x and shear_y, docs/conventions.md)
REAL_SHEAR = {"shear_x": ("press_col", -1.0), "shear_y": ("press_row", -1.0)}
REAL_DATA = os.environ.get("TOUCHLAB_REAL_SURFACE_3D", "outputs/datasets/real_surface_train.h5")


def test_label_and_sim_tilts_are_inverse_and_roll_is_the_flipped_one():
    roll, pitch = sim_tilt(math.radians(10), math.radians(-4))
    assert (roll, pitch) == pytest.approx((math.radians(-10), math.radians(-4)))
    assert label_tilt(roll, pitch) == pytest.approx((math.radians(10), math.radians(-4)))


def test_a_shear_presses_at_the_pose_plus_the_shear_in_the_labels_frame():
    offset = sim_shear_offset({"shear_x": 2.0, "shear_y": 3.0, "shear_Rz": 4.0})
    # the tap presses at pose − offset: + shear along the label frame's axes, mapped by SHEAR_SIGNS
    assert offset == {"shear_x": -2.0 * SHEAR_SIGNS["x"], "shear_y": -3.0 * SHEAR_SIGNS["y"],
                      "shear_Rz": -4.0 * SHEAR_SIGNS["Rz"]}
    assert (SHEAR_SIGNS["x"], SHEAR_SIGNS["y"]) == (-1.0, 1.0)  # the Bristol frame: the sim's turned about y


def test_datasets_collected_before_the_convention_are_read_in_it():
    old = {"roll_deg": np.array([5.0]), "pitch_deg": np.array([3.0]), "shear_x": np.array([1.0]),
           "shear_y": np.array([2.0]), "object": np.array(["disk"])}
    read = upgrade_labels(dict(old), {"config": "x", "sensor": "name: tactip_sim"})
    # version 1 → 2 negated roll and shear_x, 2 → 3 shear_x and shear_y: shear_x is back as stored
    assert read["roll_deg"][0] == -5.0 and read["shear_x"][0] == 1.0 and read["shear_y"][0] == -2.0
    assert read["pitch_deg"][0] == 3.0 and read["object"][0] == "disk"
    second = upgrade_labels(dict(old), {"sensor": "s", "pose_convention": 2})
    assert second["roll_deg"][0] == 5.0 and second["shear_x"][0] == -1.0 and second["shear_y"][0] == -2.0
    assert upgrade_labels(dict(old), {"sensor": "s", "pose_convention": VERSION})["roll_deg"][0] == 5.0
    assert upgrade_labels(dict(old), {"sensor": "s", "source": "bristol:/d"})["roll_deg"][0] == 5.0


def _tilted_taps(outputs: Path, rx: float, ry: float, shear: dict[str, float] | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
    shear = shear or {}
    spans = ",".join(f"{name}:[{value},{value}]" for name, value in shear.items())
    name = f"{rx}_{ry}_" + "_".join(f"{n}{v}" for n, v in shear.items())
    cfg = compose("collect", ["task=surface_3d", "object=flat", "taps=1", f"path={outputs / f'{name}.h5'}",
                              "tracking.enabled=false", "sensor.image_size=[64,64]", "sensor.noise_std=0",
                              "task.ranges.pose_z=[3,3]", f"task.ranges.pose_Rx=[{rx},{rx}]",
                              f"task.ranges.pose_Ry=[{ry},{ry}]", "preview_taps=1"]
                  + ([f"task.shear={{{spans}}}"] if shear else []))
    with open_dict(cfg):
        del cfg["hydra"]
    path = collect_job.run(cfg)
    with open_dataset(path) as data:
        assert data.attrs["pose_convention"] == VERSION
        np.testing.assert_allclose(data.column("pose_Rx"), rx)
        return data.images[0][data.frames // 2], np.asarray(data.attrs["reference_image"], dtype=np.uint8)


# label → (the probe's amount: degrees of tilt, mm of shear; the least move in pixels of a 64-pixel image)
PROBES = {"pose_Rx": (15.0, 2.0), "pose_Ry": (15.0, 2.0), "shear_x": (4.0, 0.4), "shear_y": (4.0, 0.4)}


@pytest.mark.integration
@pytest.mark.parametrize("label", sorted(PROBES))
def test_a_simulated_tilt_or_shear_moves_the_image_the_way_a_real_one_does(outputs, monkeypatch, label):
    monkeypatch.chdir(outputs.parent)
    measure, sign = {**REAL_PRESS, **REAL_SHEAR}[label]
    column = 1 if measure == "press_row" else 0
    amount, least = PROBES[label]
    moves = {}
    for value in (amount, -amount):
        tilt = {"pose_Rx": (value, 0.0), "pose_Ry": (0.0, value)}.get(label, (0.0, 0.0))
        shear = None if label in REAL_PRESS else {"shear_x": 0.0, "shear_y": 0.0, label: value}
        image, rest = _tilted_taps(outputs, *tilt, shear)
        moves[value] = image_motion(image, rest).press[column]
    assert np.sign(moves[amount]) == sign and np.sign(moves[-amount]) == -sign
    assert abs(moves[amount]) > least  # a clear side, not noise


@pytest.mark.real_data
def test_the_real_data_shows_the_documented_directions():
    if not Path(REAL_DATA).is_file():
        pytest.fail(f"the real surface_3d dataset is not at {REAL_DATA}: import it (docs/conventions.md) "
                    "or set TOUCHLAB_REAL_SURFACE_3D")
    with open_dataset(REAL_DATA) as data:
        images = data.load_images(np.arange(600))[:, 0]
        rest = np.asarray(data.attrs["reference_image"], dtype=np.uint8)
        labels = {c: np.asarray(data.column(c), dtype=np.float64)[:600]
                  for c in ("pose_z", "pose_Rx", "pose_Ry", "shear_x", "shear_y")}
    table = slopes(motions(images, rest), labels)
    for label, (measure, sign) in {**REAL_PRESS, **REAL_SHEAR}.items():
        assert np.sign(table[label][measure]) == sign, (label, table[label])
