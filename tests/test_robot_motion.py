"""World, simulated robot, tap/slide primitives and the rig, against real MuJoCo (no mocks)."""
from __future__ import annotations

import numpy as np
import pytest
from omegaconf import OmegaConf

from touchlab.config import CONF_DIR, compose
from touchlab.errors import SafetyLimitError, TouchlabError
from touchlab.motion import Slide, Tap, peak_frames
from touchlab.object.disk import Disk
from touchlab.plugins import build
from touchlab.pose import Pose
from touchlab.rig import build_rig
from touchlab.robot.sim import SimRobot
from touchlab.sensor.tactip_sim import TactipSim
from touchlab.world import World

MM = 1e-3


@pytest.fixture
def robot(world: World) -> SimRobot:
    return SimRobot(world, frame_rate_hz=30.0, max_depth_mm=6.0, workspace_mm=[-300, 300, -300, 300, -20, 300])


@pytest.fixture
def sensor(world: World) -> TactipSim:
    return TactipSim(world, noise_std=0.0)


def at_edge(disk: Disk, r: float = 0.0) -> Pose:
    return Pose(0.0, disk.radius + r, 0.0, yaw=np.pi / 2)


def test_depth_render_sees_the_object_in_the_sensor_frame(world: World, disk: Disk) -> None:
    world.set_sensor_pose(Pose(0.0, disk.radius, disk.surface_z() - 2 * MM))  # yaw 0: object towards −y
    heights = world.render_depth(40)
    assert heights.shape == (40, 40)
    np.testing.assert_allclose(heights[-5:].mean(), disk.surface_z(), atol=1e-4)  # bottom rows = sensor −y
    assert heights[:5].max() == 0.0
    world.set_sensor_pose(Pose(0.0, disk.radius, disk.surface_z() - 2 * MM, yaw=np.pi / 2))
    turned = world.render_depth(40)  # sensor x now along the outward normal: object on the left
    assert turned[:, :5].min() > 0.9 * disk.surface_z() and turned[:, -5:].max() == 0.0


def test_robot_moves_the_sensor_body(world: World, robot: SimRobot) -> None:
    target = Pose(0.01, 0.02, 0.03, 0.0, 0.0, 0.4)
    robot.move_to(target)
    assert robot.pose == target
    body = world.data.body("sensor")
    np.testing.assert_allclose(body.xpos, [0.01, 0.02, 0.03], atol=1e-9)
    np.testing.assert_allclose(body.xquat, target.quaternion(), atol=1e-9)


def test_depth_past_the_safety_limit_is_refused(disk: Disk, robot: SimRobot) -> None:
    safe = Pose(0.0, 0.0, disk.surface_z() + 0.01)
    robot.move_to(safe)
    too_deep = safe.moved(z=disk.surface_z() - 7 * MM)
    with pytest.raises(SafetyLimitError, match=r"7\.00 mm.*max_depth_mm=6"):
        robot.move_to(too_deep)
    with pytest.raises(SafetyLimitError, match=r"7\.00 mm"):
        robot.move_linear(too_deep, 0.5)  # refused at the request, before any step
    assert robot.pose == safe
    robot.move_to(safe.moved(z=disk.surface_z() - 6 * MM))  # exactly at the limit is allowed
    with pytest.raises(TouchlabError, match=r"x=400\.0 mm is outside the workspace"):
        robot.move_to(safe.moved(x=0.4))


def test_tap_gives_about_twenty_frames_down_and_up(disk: Disk, robot: SimRobot, sensor: TactipSim) -> None:
    tap = Tap(start_above_mm=1.5, depth_mm=5.0, duration_s=0.7)
    sensor.reset(0)
    result = tap.run(robot, sensor, at_edge(disk, -2 * MM))
    assert result.frames.shape == (21, 128, 128) and result.frames.dtype == np.uint8
    z = np.array([p.z for p in result.poses]) - disk.surface_z()
    np.testing.assert_allclose([z[0], z.min(), z[-1]], [1.5 * MM, -3.5 * MM, 1.5 * MM], atol=1e-9)
    assert int(np.argmin(z)) == 10
    np.testing.assert_array_equal(result.frames[0], sensor.reference_image())  # starts out of contact
    assert np.abs(sensor.shear).max() == 0.0


def test_peak_frames_are_the_seven_around_the_deepest(disk: Disk, robot: SimRobot, sensor: TactipSim) -> None:
    sensor.reset(0)
    result = Tap().run(robot, sensor, at_edge(disk, -2 * MM))
    kept, peak = peak_frames(result.frames, keep=7, return_peak=True)
    assert peak == 10 and kept.shape == (7, 128, 128)
    np.testing.assert_array_equal(kept, result.frames[7:14])


@pytest.mark.parametrize(("r", "keep"), [(-2 * MM, 7), (4 * MM, 7), (-5 * MM, 5), (0.0, 1)])
def test_early_stopped_tap_keeps_the_same_frames_as_a_full_tap(disk: Disk, robot: SimRobot, world: World,
                                                               r: float, keep: int) -> None:
    noisy = TactipSim(world, noise_std=3.0)
    noisy.reset(5)
    full = Tap().run(robot, noisy, at_edge(disk, r))
    noisy.reset(5)
    after = keep - 1 - keep // 2
    short = Tap().run(robot, noisy, at_edge(disk, r), stop_after_peak=after)
    kept, peak = peak_frames(full.frames, keep, return_peak=True)
    first_up = 12  # frames 0..10 start and go down; the stop is checked from the first frame of the lift
    assert len(short.frames) == max(peak + after + 1, first_up) < len(full.frames)  # the lift is not rendered
    np.testing.assert_array_equal(short.frames, full.frames[:len(short.frames)])
    np.testing.assert_array_equal(peak_frames(short.frames, keep), kept)
    assert robot.pose.z == pytest.approx(disk.surface_z() + 1.5 * MM)  # back above the surface


def test_peak_frames_window_is_clipped_at_the_ends() -> None:
    frames = np.zeros((10, 4, 4), dtype=np.uint8)
    frames[1] = 200
    _, peak = peak_frames(frames, keep=5, return_peak=True)
    assert peak == 1
    np.testing.assert_array_equal(peak_frames(frames, keep=5), frames[0:5])
    frames[1] = 0
    frames[9] = 200
    np.testing.assert_array_equal(peak_frames(frames, keep=5), frames[5:10])
    with pytest.raises(TouchlabError, match="cannot keep 11 frames"):
        peak_frames(frames, keep=11)


def test_slide_keeps_depth_and_shears_against_the_motion(disk: Disk, robot: SimRobot, sensor: TactipSim) -> None:
    slide = Slide(start_above_mm=1.5, drop_mm=3.0, frames_per_move=5)
    sensor.reset(0)
    start = at_edge(disk, -3 * MM)
    slide.start(robot, sensor, start)
    depth = disk.surface_z() - robot.pose.z
    np.testing.assert_allclose(depth, 1.5 * MM, atol=1e-9)
    assert np.abs(sensor.shear).max() == 0.0  # lowering is not sliding
    # 3 mm along the tangent: world −x at 12 o'clock is sensor +y at yaw π/2, so shear goes to −y.
    frames = slide.move(robot, sensor, start.moved(x=start.x - 3 * MM))
    assert frames.shape == (5, 128, 128)
    np.testing.assert_allclose(disk.surface_z() - robot.pose.z, depth, atol=1e-12)
    contact = sensor.last_uplift > 0.2 * MM
    assert contact.sum() > 10 and np.all(sensor.shear[contact, 1] < -0.5 * MM)
    slide.lift(robot, sensor)
    assert np.abs(sensor.shear).max() == 0.0


def test_bad_sensor_config_names_the_key(world: World) -> None:
    with pytest.raises(TouchlabError, match=r"pin_rings=0.*allowed \[1"):
        TactipSim(world, pin_rings=0)


def test_build_rig_from_the_composed_config() -> None:
    cfg = compose("show", ["sensor.noise_std=0"])
    with build_rig(cfg) as rig:
        assert isinstance(rig.robot, SimRobot) and isinstance(rig.sensor, TactipSim)
        assert rig.robot.world is rig.world and rig.sensor.world is rig.world
        assert rig.world.obj is rig.object and rig.sensor.image_shape == (128, 128)
        tap = build(OmegaConf.load(CONF_DIR / "motion" / "tap.yaml"), Tap, kind="motion")
        result = tap.run(rig.robot, rig.sensor, at_edge(rig.object))
        assert result.frames.shape[0] == 21


def test_bad_sensor_key_through_the_plugin_builder() -> None:
    cfg = compose("show", ["sensor.pad_radius_mm=-5"])
    with pytest.raises(TouchlabError, match=r"sensor key pad_radius_mm=-5"):
        build_rig(cfg)


def test_show_tap_writes_the_strip(outputs) -> None:  # noqa: ANN001 - the conftest fixture
    from touchlab.jobs.show import run

    path = run(compose("show", ["what=tap", "sensor.noise_std=0"]))
    assert path == outputs / "show" / "tap_strip.png" and path.stat().st_size > 10_000
