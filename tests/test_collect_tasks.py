"""Collection for every task: poses drawn from the task's ranges, depth and tilt in the sim sensor,
shear perturbations, the flat object and the real sensor's preprocessing (real MuJoCo, the real CLI)."""
from __future__ import annotations

import math
import re
import subprocess

import h5py
import numpy as np
import pytest
from omegaconf import OmegaConf

from conftest import TOUCHLAB, cli_env
from touchlab.config import CONF_DIR, compose
from touchlab.dataset import open_dataset
from touchlab.errors import SafetyLimitError, TouchlabError
from touchlab.jobs import collect
from touchlab.motion import Tap, peak_frames
from touchlab.object.disk import Disk
from touchlab.object.flat import Flat
from touchlab.pose import Pose
from touchlab.robot.sim import SimRobot
from touchlab.sensor.tactip_sim import TactipSim
from touchlab.world import World

MM = 1e-3
TINY = ["tracking.enabled=false", "sensor.image_size=[48,48]", "sensor.noise_std=0"]


def touchlab(outputs, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([TOUCHLAB, "collect", *args], capture_output=True, text=True, env=cli_env(outputs),
                          timeout=300)


def labels_of(path) -> dict[str, np.ndarray]:
    """Every label column of a dataset file (read with h5py: extra columns such as shear_* included)."""
    with h5py.File(path, "r") as f:
        return {name: f["labels"][name][:] for name in f["labels"]}


@pytest.fixture(scope="module")
def flat():
    return Flat()


@pytest.fixture(scope="module")
def flat_rig(flat):
    with World(flat) as world:
        sensor = TactipSim(world, image_size=(48, 48), noise_std=0.0)
        yield SimRobot(world), sensor


def test_edge_2d_draws_the_papers_taps():
    """task=edge_2d (the default) draws the very numbers the collection drew before tasks existed."""
    cfg = compose("collect", [])
    pinned = {(0, 0): (0.0035544253098218144, -0.36161818439909466, -0.016023046722280686, -0.016876369204858445),
              (0, 5): (-0.00026795848052807794, 0.0750040483181007, -0.003091392172448087, -0.004576139688365228),
              (7, 1): (0.005552114265052112, -0.6095832591549548, -0.010852536411757319, -0.01186980057975501)}
    for (seed, tap), values in pinned.items():
        cfg.seed = seed
        target = collect.draw_target(cfg, tap)
        assert (target.r, target.theta, target.roll, target.pitch) == values
        assert target.depth == 3.5 * MM and target.y == 0.0 and target.shear == {}
    assert collect.kept_frames(cfg) == ("peak", 7)
    assert collect.label_columns_for(cfg).keys() == {"r_mm", "theta_deg", "roll_deg", "pitch_deg", "depth_mm",
                                                     "contour_index", "object"}


def test_the_papers_range_keys_override_the_tasks_ranges():
    cfg = compose("collect", ["r_range_mm=[1,2]", "theta_range_deg=[10,10]", "tilt_jitter_deg=0"])
    assert collect.collection_ranges(cfg)["pose_x"] == (1.0, 2.0)
    target = collect.draw_target(cfg, 3)
    assert 1 * MM <= target.r <= 2 * MM and target.theta == math.radians(10) and target.roll == target.pitch == 0.0


def test_an_edge_2d_collection_taps_as_the_motion_alone_would(outputs):
    """The images of an edge_2d dataset are those of the paper's tap (the motion's own depth) at the drawn poses."""
    proc = touchlab(outputs, "taps=3", "dataset=e2", *TINY)
    assert proc.returncode == 0, proc.stderr
    cfg = compose("collect", TINY)
    disk = Disk()
    with World(disk) as world, open_dataset(outputs / "datasets" / "e2.h5") as data:
        robot, sensor = SimRobot(world), TactipSim(world, **_sensor_keys(cfg))
        contour = disk.contour
        index = contour.index_facing(math.pi / 2)
        for k in range(3):
            target = collect.draw_target(cfg, k)
            sensor.reset(seed=k)
            result = Tap().run(robot, sensor, contour.edge_pose(index, target.r, target.theta, 0.0,
                                                                *target.sensor_tilt()))
            np.testing.assert_array_equal(data.images[k], peak_frames(result.frames, 7))


def _sensor_keys(cfg) -> dict:
    keys = OmegaConf.to_container(cfg.sensor, resolve=True)
    keys.pop("_target_")
    return keys


def test_surface_3d_collection_labels_depth_and_tilt_within_the_tasks_ranges(outputs):
    proc = touchlab(outputs, "task=surface_3d", "object=flat", "taps=8", "dataset=s3", *TINY)
    assert proc.returncode == 0, proc.stderr
    labels = labels_of(outputs / "datasets" / "s3.h5")
    assert np.all((labels["depth_mm"] >= 0.5 - 1e-9) & (labels["depth_mm"] <= 6.0 + 1e-9))
    assert np.all(np.abs(labels["roll_deg"]) <= 25) and np.all(np.abs(labels["pitch_deg"]) <= 25)
    assert np.ptp(labels["depth_mm"]) > 2 and np.ptp(labels["roll_deg"]) > 15 and np.ptp(labels["pitch_deg"]) > 15
    np.testing.assert_array_equal(labels["r_mm"], 0.0)
    cfg = compose("collect", ["task=surface_3d", "object=flat", *TINY])
    drawn = [collect.draw_target(cfg, k) for k in range(8)]
    np.testing.assert_allclose(labels["depth_mm"], [t.depth / MM for t in drawn], atol=1e-9)  # the read frame's
    with open_dataset(outputs / "datasets" / "s3.h5") as data:
        assert data.images.shape[1] == 1 and data.attrs["task"] == "surface_3d"


def test_a_deeper_press_on_the_flat_changes_the_image_more(flat_rig):
    robot, sensor = flat_rig
    rest = sensor.reference_image().astype(float)
    change = []
    for depth in (1.0, 3.0, 5.0):
        sensor.reset(seed=0)
        result = Tap().run(robot, sensor, Pose(yaw=math.pi / 2), depth=depth * MM)
        change.append(np.sqrt(np.mean((result.frames[result.read_index] - rest) ** 2)))
        assert result.poses[result.read_index].z == pytest.approx(Flat().surface_z() - depth * MM)
    assert change[0] < change[1] < change[2]


@pytest.mark.parametrize("roll_deg, pitch_deg, side", [(20, 0, (0, -1)), (-20, 0, (0, 1)), (0, 20, (1, 0)),
                                                       (0, -20, (-1, 0))])
def test_a_tilted_pad_presses_the_surface_deeper_on_its_lower_side(flat_rig, flat, roll_deg, pitch_deg, side):
    """Sensor-frame contact centroid: roll lowers the pad's −y side, pitch its +x side."""
    _, sensor = flat_rig
    pose = Pose(z=flat.surface_z() - 1 * MM, roll=math.radians(roll_deg), pitch=math.radians(pitch_deg))
    h = sensor.indentation(pose)
    level = sensor.indentation(pose.moved(roll=0.0, pitch=0.0))
    assert h.max() > 2 * level.max()  # deeper than the tip's depth on the lower side
    centroid = np.array([h @ sensor.contact.sample_x, h @ sensor.contact.sample_y]) / h.sum()
    assert centroid @ np.array(side) > 5 * MM and abs(centroid @ np.array(side[::-1])) < 1 * MM


def test_a_tilt_the_sim_cannot_represent_is_refused_before_any_tap(outputs, flat_rig, flat):
    _, sensor = flat_rig
    with pytest.raises(SafetyLimitError, match="exceeds the 40° the simulated pad represents"):  # a follow fails
        sensor.indentation(Pose(z=flat.surface_z(), roll=math.radians(45)))
    proc = touchlab(outputs, "task=surface_3d", "object=flat", "taps=2", "task.ranges.pose_Rx=[-45,45]", *TINY)
    assert proc.returncode == 2 and "pose_Rx" in proc.stderr and "40°" in proc.stderr
    proc = touchlab(outputs, "task=surface_3d", "object=flat", "taps=2", "task.ranges.pose_z=[1,8]", *TINY)
    assert proc.returncode == 2 and "deepest press (8 mm)" in proc.stderr and "max_depth_mm=6" in proc.stderr
    assert not (outputs / "datasets" / "train.h5").exists()


def test_shear_is_stored_as_labels_and_changes_the_image(outputs, flat_rig, flat):
    shear = "task.shear={shear_x:[-3,3],shear_y:[-3,3],shear_Rz:[-5,5]}"
    proc = touchlab(outputs, "task=surface_3d", "object=flat", "taps=4", "dataset=sh", shear, *TINY)
    assert proc.returncode == 0, proc.stderr
    labels = labels_of(outputs / "datasets" / "sh.h5")
    for name, bound in (("shear_x", 3), ("shear_y", 3), ("shear_Rz", 5)):
        assert np.all(np.abs(labels[name]) <= bound) and np.ptp(labels[name]) > 0
    robot, sensor = flat_rig
    contact = Pose(yaw=math.pi / 2)
    frames = {}
    for name, offset in (("none", None), ("slide", Pose(x=2 * MM)), ("twist", Pose(yaw=math.radians(5)))):
        sensor.reset(seed=0)
        result = Tap().run(robot, sensor, contact, depth=3 * MM, shear=offset)
        assert result.poses[result.read_index].x == pytest.approx(0.0, abs=1e-12)  # read at the labelled pose
        frames[name] = result.frames[result.read_index].astype(int)
    assert np.abs(frames["slide"] - frames["none"]).max() > 30
    assert np.abs(frames["twist"] - frames["none"]).max() > 30
    sensor.reset(seed=0)  # a twist in contact: each contacting pin lags against its own motion
    pressed = Pose(z=flat.surface_z() - 3 * MM, yaw=math.pi / 2)
    robot.move_to(pressed)
    sensor.read()
    for _ in robot.move_linear(pressed.moved(yaw=pressed.yaw + math.radians(5)), 0.3):
        sensor.read()
    lag = np.sum(sensor.shear * sensor.twist_arm, axis=1)
    assert np.all(lag <= 1e-15) and lag.min() < 0
    np.testing.assert_allclose(np.sum(sensor.shear * sensor.outward, axis=1), 0.0, atol=1e-12)  # tangential


def test_edge_5d_varies_offset_depth_tilt_and_angle(outputs):
    proc = touchlab(outputs, "task=edge_5d", "taps=6", "dataset=e5", *TINY)
    assert proc.returncode == 0, proc.stderr
    labels = labels_of(outputs / "datasets" / "e5.h5")
    ranges = OmegaConf.load(CONF_DIR / "task" / "edge_5d.yaml").ranges
    for column, component in (("r_mm", "pose_x"), ("depth_mm", "pose_z"), ("roll_deg", "pose_Rx"),
                              ("pitch_deg", "pose_Ry"), ("theta_deg", "pose_Rz")):
        lo, hi = ranges[component]
        assert np.all((labels[column] >= lo - 1e-6) & (labels[column] <= hi + 1e-6)) and np.ptp(labels[column]) > 0


def test_sim_images_through_the_real_sensors_preprocessing(outputs):
    """Crop, adaptive threshold, circular mask and resize: binary pins inside the mask, black outside."""
    for name, size in (("binary", 120), ("small", 32)):
        chain = f"preprocess={{crop:[20,0,120,120],threshold:[31,-5],circle_mask_radius:60,size:[{size},{size}]}}"
        proc = touchlab(outputs, "task=surface_3d", "object=flat", "taps=2", f"dataset={name}", chain,
                        "tracking.enabled=false", "sensor.image_size=[120,160]")
        assert proc.returncode == 0, proc.stderr
    with open_dataset(outputs / "datasets" / "binary.h5") as data:
        images = np.asarray(data.images[:])
        assert images.shape == (2, 1, 120, 120) and set(np.unique(images)) == {0, 255}
        assert 0.05 < (images == 255).mean() < 0.5  # the pins' white dots
        assert images[:, :, :8, :8].max() == 0 and images[:, :, -8:, -8:].max() == 0  # outside the mask
    with open_dataset(outputs / "datasets" / "small.h5") as data:
        assert data.images.shape == (2, 1, 32, 32) and data.attrs["reference_image"].shape == (32, 32)


def test_the_flat_slab_is_flat_under_a_pad_at_its_centre(flat):
    heights = flat.height_map().sample(np.linspace(-0.03, 0.03, 61), np.linspace(0.03, -0.03, 61))
    np.testing.assert_allclose(heights, flat.surface_z(), atol=1e-7)
    index = flat.contour.index_facing(math.pi / 2)
    centre = flat.contour.edge_pose(index, -flat.tap_inset, 0.0)
    assert abs(centre.x) < 1e-6 and abs(centre.y) < 1e-6
    with pytest.raises(TouchlabError, match="diameter_mm"):
        Flat(diameter_mm=-1)


def test_the_depth_camera_path_sees_a_tilted_pad_as_the_raster_does(flat):
    with World(flat) as world:
        raster = TactipSim(world, noise_std=0.0)
        camera = TactipSim(world, noise_std=0.0, height_source="depth_camera")
        pose = Pose(z=flat.surface_z() - 2 * MM, roll=math.radians(20), pitch=math.radians(-10), yaw=0.3)
        world.set_sensor_pose(pose)
        expected = raster.indentation(pose)
        assert expected.max() > 3 * MM  # deeper than the tip (2 mm) on the lower side
        np.testing.assert_allclose(camera.indentation(pose), expected, atol=0.05 * MM)
        assert world.sensor_pose == pose


@pytest.mark.parametrize("spec, words", [
    ("{crop:[0,0,10]}", "must map size"),
    ("{size:[32,32],crop:[0,0,10]}", "preprocess.crop"),
    ("{size:[32,32],threshold:[30,5]}", "threshold_block=30 must be 0 (off) or an odd number"),
    ("{size:[32,32],threshold:5}", "preprocess.threshold"),
    ("{size:[32,32],circle_mask_radius:-1}", "circle_mask_radius"),
    ("{size:[a,b]}", "must hold numbers"),
])
def test_a_bad_preprocess_is_one_clear_error(spec, words):
    cfg = compose("collect", [f"preprocess={spec}"])
    with pytest.raises(TouchlabError, match=re.escape(words)):
        collect.preprocessing(cfg)
