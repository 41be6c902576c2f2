"""The batched simulated TacTip equals N single ones: same pins, same shear, the same pixels within a tolerance.

Tolerance of the images (OpenCV blends a dot's anti-aliased edge over another's where the batch multiplies
their coverage, and rounds each blend to uint8): mean |difference| below 0.05 grey levels and at most
``MAX_PIXEL_DIFF`` at any pixel; pin positions and shear equal to 1e-9 pixel / metre.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from touchlab.errors import TouchlabError
from touchlab.object.disk import Disk
from touchlab.pose import Pose
from touchlab.sensor.batch_draw import BatchDrawer
from touchlab.sensor.tactip_batch import TactipBatch
from touchlab.sensor.tactip_sim import TactipSim
from touchlab.world import World

MM = 1e-3
MAX_PIXEL_DIFF = 3
MEAN_PIXEL_DIFF = 0.05
# Every shear and skin effect of the model switched on (the calibrated conf/sensor/tactip_sim.yaml, plus edge shear
# and tilt jitter), so each code path of the batch is compared.
SENSOR = dict(pin_length_mm=3.984, membrane_sigma_mm=1.9363, drape_length_mm=2.3241, shear_max_mm=0.1188,
              shear_length_mm=0.0752, press_shear_mm=0.189, press_shear_length_mm=1.744, edge_shear_mm=0.2,
              normal_push=0.6884, tilt_jitter_deg=1.0)


def random_motions(disk: Disk, count: int, seed: int) -> list[np.ndarray]:
    """Frames ``[count, 6]`` of ``count`` contacts at random places around the disk's edge (on and off it),
    tilted up to 20°: from above, pressing, sliding, twisting and lifting, so shear builds and fades."""
    rng = np.random.default_rng(seed)
    angle = rng.uniform(0, 2 * np.pi, count)
    r = rng.uniform(-8 * MM, 10 * MM, count)
    start = np.column_stack([(disk.radius + r) * np.cos(angle), (disk.radius + r) * np.sin(angle),
                             np.full(count, disk.surface_z() + 1 * MM), rng.uniform(-0.2, 0.2, count),
                             rng.uniform(-0.2, 0.2, count), angle + rng.uniform(-0.8, 0.8, count)])
    moves = [(0, 0, 0, 0)] + [(0, 0, -0.8 * MM, 0)] * 5 + [(0.3 * MM, 0.1 * MM, 0, 0)] * 2 + \
            [(0, 0, 0, 0.03)] * 2 + [(0.2 * MM, 0, 0, 0.02)] + [(0, 0, 0.7 * MM, 0)] * 3
    frames, pose = [], start.copy()
    for dx, dy, dz, dyaw in moves:
        pose = pose.copy()
        pose[:, 0] += dx
        pose[:, 1] += dy
        pose[:, 2] += dz
        pose[:, 5] += dyaw
        frames.append(pose)
    return frames


def read_singles(sensor: TactipSim, world: World, frames: list[np.ndarray], seeds: list[int]):
    """Each member's frames read by the single sensor, reset with its seed: images, pins and shear per frame."""
    images, pins, shear = [], [], []
    for member, seed in enumerate(seeds):
        sensor.reset(seed=seed)
        member_images, member_pins, member_shear = [], [], []
        for frame in frames:
            world.set_sensor_pose(Pose.from_array(frame[member]))
            member_images.append(sensor.read())
            member_pins.append(sensor.last_pins.copy())
            member_shear.append(sensor.shear + sensor.press_shear + sensor.edge_shear)
        images.append(member_images), pins.append(member_pins), shear.append(member_shear)
    return np.array(images).swapaxes(0, 1), np.array(pins).swapaxes(0, 1), np.array(shear).swapaxes(0, 1)


def test_batch_equals_single_sensors_on_random_poses(world: World, disk: Disk) -> None:
    sensor = TactipSim(world, **SENSOR)
    frames = random_motions(disk, 24, seed=3)
    seeds = [11 * k + 5 for k in range(24)]
    images, pins, shear = read_singles(sensor, world, frames, seeds)
    batch = TactipBatch(sensor, 24, seeds=seeds)
    touched = 0
    for k, frame in enumerate(frames):
        got = batch.read(frame)
        np.testing.assert_allclose(batch.last_pins, pins[k], rtol=0, atol=1e-9)
        np.testing.assert_allclose(batch.shear + batch.press_shear + batch.edge_shear, shear[k], rtol=0, atol=1e-12)
        diff = np.abs(got.astype(int) - images[k])
        assert diff.mean() < MEAN_PIXEL_DIFF and diff.max() <= MAX_PIXEL_DIFF, (k, diff.mean(), diff.max())
        touched += int(np.abs(pins[k] - sensor.reference_pins).max(axis=(1, 2)).__gt__(0.5).sum())
    assert touched > 100  # most frames deform the skin: the comparison is not of resting pins
    assert np.abs(shear).max() > 0.05 * MM  # and shear built up


def test_a_tap_back_up_reuses_the_way_downs_fields_and_equals_single_sensors(world: World, disk: Disk) -> None:
    """A tap's way up passes its way down's depths: those frames reuse the stored membrane fields (the drape runs
    on fewer rows) and still equal the single sensors' (the press shear differs on the way up); a move across
    the table drops a member's stored fields."""
    sensor = TactipSim(world, **SENSOR)
    down = random_motions(disk, 12, seed=5)[:6]
    slid = down[-1].copy()
    slid[6:, 0] += 0.4 * MM  # half the members slide before lifting: their way up is at a new place
    frames = down + [slid] + [np.where(np.arange(12)[:, None] < 6, frame, slid * [1, 1, 0, 1, 1, 1]
                                       + frame * [0, 0, 1, 0, 0, 0]) for frame in down[::-1]]
    seeds = list(range(12))
    images, pins, _ = read_singles(sensor, world, frames, seeds)
    batch = TactipBatch(sensor, 12, seeds=seeds)
    draped_rows, drape = [], batch._drape
    batch._drape = lambda h: draped_rows.append(len(h)) or drape(h)
    for k, frame in enumerate(frames):
        if k == len(down) + 1:
            draped_down, draped_rows[:] = sum(draped_rows), []
        got = batch.read(frame)
        np.testing.assert_allclose(batch.last_pins, pins[k], rtol=0, atol=1e-9)
        diff = np.abs(got.astype(int) - images[k])
        assert diff.mean() < MEAN_PIXEL_DIFF and diff.max() <= MAX_PIXEL_DIFF, (k, diff.mean(), diff.max())
    assert draped_down > 6 * len(down) and 0 < sum(draped_rows) <= 6 * len(down)  # only the members that slid drape again


def test_reset_restarts_only_the_members_named(world: World, disk: Disk) -> None:
    sensor = TactipSim(world, **SENSOR)
    frames = random_motions(disk, 4, seed=8)
    batch = TactipBatch(sensor, 4, seeds=[1, 2, 3, 4])
    first = [batch.read(frame) for frame in frames[:8]]
    batch.reset([2], members=[1])
    assert not batch.shear[1].any() and batch.shear[0].any()
    again = TactipBatch(sensor, 1, seeds=[2])
    for k, frame in enumerate(frames[:8]):
        np.testing.assert_array_equal(again.read(frame[1:2])[0], first[k][1])


@pytest.mark.parametrize("looks", [{}, {"image_scale": 1.2, "blur_px": 0.8, "brightness_gain": 1.5}])
def test_sprites_draw_opencv_dots(world: World, looks: dict) -> None:
    """Dots apart from each other, no noise: the pasted sprites are OpenCV's own dots, also where the image
    border cuts them (``image_scale`` 1.2 puts the outer pins past it) and under the blur."""
    sensor = TactipSim(world, **{"blur_px": 0.0, "noise_std": 0.0, **looks})
    rng = np.random.default_rng(0)
    uv = sensor.reference_pins[None] + rng.uniform(-0.5, 0.5, (20, 127, 2))
    radius = sensor.reference_dot_radii[None] * rng.uniform(0.9, 1.5, (20, 127))
    drawn = BatchDrawer(sensor.camera, float(sensor.reference_dot_radii.max())).clean(uv, radius)
    single = np.stack([sensor.camera.draw(uv[i], radius[i], None) for i in range(20)])
    diff = np.abs(drawn.astype(int) - single)
    assert diff.max() <= 2 and (diff > 0).mean() < 1e-3
    if looks:
        assert (uv < 0).any() and diff[:, :, :3].max() <= 2  # dots were cut at the border, and drawn as cut


def test_batch_refuses_what_it_does_not_model(world: World) -> None:
    with pytest.raises(TouchlabError, match="height_source=raster"):
        TactipBatch(TactipSim(world, output="depth"), 2)
    with pytest.raises(TouchlabError, match="release_length_mm"):
        TactipBatch(TactipSim(world, release_length_mm=1.0), 2)
    batch = TactipBatch(TactipSim(world), 2)
    with pytest.raises(TouchlabError, match=r"shape \(2, 6\)"):
        batch.read(np.zeros((3, 6)))
    tilted = np.array([[0.0, 0.0, 0.1, math.radians(45), 0.0, 0.0]] * 2)
    with pytest.raises(TouchlabError, match="exceeds"):
        batch.read(tilted)
