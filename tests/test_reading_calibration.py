"""The reading calibration (touchlab.reading_calibration): the fit of a misreading, the constants that undo it,
and that those constants do to the simulator what the fit assumes (the depth map and the camera turn's sense)."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from omegaconf import open_dict

from touchlab.config import compose
from touchlab.dataset import open_dataset
from touchlab.errors import TouchlabError
from touchlab.image_motion import image_motion
from touchlab.jobs import collect as collect_job
from touchlab.object.disk import Disk
from touchlab.pose import Pose
from touchlab.reading_calibration import read, updated
from touchlab.sensor.tactip_sim import TactipSim
from touchlab.world import World

MM = 1e-3


def _misread(turn_deg: float, gain: float, depth_gain: float, depth_offset: float, taps: int = 300,
             noise: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(3)
    true = np.column_stack([rng.uniform(1, 5, taps), rng.uniform(-25, 25, taps), rng.uniform(-25, 25, taps)])
    t = (true[:, 1] + 1j * true[:, 2]) * gain * np.exp(1j * math.radians(turn_deg))
    pred = np.column_stack([depth_offset + depth_gain * true[:, 0], t.real, t.imag])
    return true, pred + noise * rng.standard_normal(pred.shape)


def test_a_reading_recovers_the_turn_gain_and_depth_map_it_was_made_with():
    true, pred = _misread(18.0, 0.8, 0.78, -0.37, noise=0.5)
    reading = read(true, pred, ("z", "Rx", "Ry"))
    assert reading.turn_deg == pytest.approx(18.0, abs=0.5)
    assert reading.tilt_gain == pytest.approx(0.8, abs=0.02)
    assert reading.depth_gain == pytest.approx(0.78, abs=0.02)
    assert reading.depth_error_mm == pytest.approx(np.mean(pred[:, 0] - true[:, 0]))
    assert reading.taps == 300
    assert reading.mae["Rx"] == pytest.approx(np.mean(np.abs(pred[:, 1] - true[:, 1])))
    assert reading.score(reading) == pytest.approx(1.0)


def test_the_update_turns_the_camera_back_and_moves_the_depth_zero_by_the_mean_error():
    # a shrunk reading (slopes 0.6) that is 0.5 mm shallow on average: the slopes are no rig evidence
    true, pred = _misread(18.0, 0.6, 0.6, 0.7)
    reading = read(true, pred, ("z", "Rx", "Ry"))
    new, notes = updated({"image_rotation_deg": 2.0, "depth_offset_mm": 0.2}, reading)
    assert notes == []
    assert new["image_rotation_deg"] == pytest.approx(2.0 - 18.0)
    assert reading.depth_error_mm == pytest.approx(0.7 - 0.4 * np.mean(true[:, 0]))
    assert new["depth_offset_mm"] == pytest.approx(0.2 - reading.depth_error_mm)


def test_a_reading_needs_the_surface_targets_and_varied_labels_and_keeps_what_it_cannot_read():
    true, pred = _misread(0.0, 1.0, 1.0, 0.0)
    with pytest.raises(TouchlabError, match="targets z, Rx, Ry"):
        read(true[:, :2], pred[:, :2], ("r", "theta"))
    with pytest.raises(TouchlabError, match="at least 10"):
        read(true[:5], pred[:5], ("z", "Rx", "Ry"))
    constant_depth = np.column_stack([np.full(len(true), 2.0), 0.9 * pred[:, 1] - 0.4 * pred[:, 2],
                                      0.4 * pred[:, 1] + 0.9 * pred[:, 2]])
    old = {"image_rotation_deg": 1.0, "depth_offset_mm": 0.3}
    new, notes = updated(old, read(true, constant_depth, ("z", "Rx", "Ry")))
    assert new["depth_offset_mm"] == 0.3  # a depth it does not read: kept
    assert new["image_rotation_deg"] == pytest.approx(1.0 - math.degrees(math.atan2(0.4, 0.9)))
    assert len(notes) == 1 and "depth_offset_mm kept" in notes[0]


def test_the_updated_offset_presses_at_z_as_the_old_one_at_the_read_depth(world: World, disk: Disk):
    error = -0.6  # the sim model reads the real taps 0.6 mm shallow
    true, pred = _misread(0.0, 1.0, 1.0, error)
    old = {"image_rotation_deg": 0.0, "depth_offset_mm": 0.2}
    new, _ = updated(old, read(true, pred, ("z", "Rx", "Ry")))
    before = TactipSim(world, skin_give=0.1, depth_offset_mm=old["depth_offset_mm"])
    after = TactipSim(world, skin_give=0.1, depth_offset_mm=new["depth_offset_mm"])
    for z in (2.0, 3.5, 5.0):
        at = Pose(0.0, 0.0, disk.surface_z() - z * MM)
        read_at = Pose(0.0, 0.0, disk.surface_z() - (z + error) * MM)
        np.testing.assert_allclose(after.indentation(at), before.indentation(read_at), atol=1e-9)


def _press(outputs: Path, rx: float, ry: float, rotation: float) -> np.ndarray:
    """The change centroid (column, row; pixels from the centre) of a 3 mm surface tap at (rx, ry) degrees,
    the sim's image turned by ``rotation`` degrees."""
    path = outputs / f"tap_{rx:.2f}_{ry:.2f}_{rotation:g}.h5"
    cfg = compose("collect", ["task=surface_3d", "object=flat", "taps=1", f"path={path}", "tracking.enabled=false",
                              "sensor.image_size=[64,64]", "sensor.noise_std=0", "task.ranges.pose_z=[3,3]",
                              f"task.ranges.pose_Rx=[{rx},{rx}]", f"task.ranges.pose_Ry=[{ry},{ry}]",
                              f"sensor.image_rotation_deg={rotation}", "preview_taps=0"])
    with open_dict(cfg):
        del cfg["hydra"]
    with open_dataset(collect_job.run(cfg)) as data:
        image = data.images[0][data.frames // 2]
        rest = np.asarray(data.attrs["reference_image"], dtype=np.uint8)
    return image_motion(image, rest).press


@pytest.mark.integration
def test_turning_the_image_by_alpha_reads_as_the_tilt_turned_by_minus_alpha(outputs, monkeypatch):
    """The sense the update relies on: a tilt t = Rx + i·Ry imaged by a camera turned by α presses where
    the unturned camera sees t·e^(−iα) press."""
    monkeypatch.chdir(outputs.parent)
    alpha, t = 30.0, 15.0 + 0.0j
    turned_t = t * np.exp(-1j * math.radians(alpha))
    turned = _press(outputs, t.real, t.imag, alpha)
    expected = _press(outputs, turned_t.real, turned_t.imag, 0.0)
    plain = _press(outputs, t.real, t.imag, 0.0)
    angle = lambda p: math.degrees(math.atan2(p[1], p[0]))  # noqa: E731 - a one-line helper
    assert abs(angle(turned) - angle(expected)) < 6.0
    assert abs(abs(angle(turned) - angle(plain)) - alpha) < 6.0  # the turn is there, not absent
