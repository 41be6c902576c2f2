"""robot=arm through its wrist singularity: the dome's route tilts the sensor through the pose where the wrist's
two roll axes line up, and a contact there turned a little about the lost axis (as a learned perception's
tilt reading turns it) swings the wrist onto its twin branch, whose roll sits at its ±180° limit. The arm
keeps the branch with the wrist roll near zero (the same tool pose), so such poses stay reachable (real
MuJoCo, real mink)."""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from touchlab.object.dome import Dome
from touchlab.pose3d import frame_with_axis, pose_from_matrix, rot_x
from touchlab.robot.arm import ArmRobot
from touchlab.robot.arm_model import WRIST_PITCH, WRIST_ROLL, wrist_twin
from touchlab.world import World

MM = 1e-3


@pytest.fixture
def dome_arm():
    dome = Dome()
    with World(dome) as world:
        yield dome, ArmRobot(world)


def rolled_route_poses(dome: Dome, roll_deg: float, above: float, every: int = 4) -> list:
    """Poses along the dome's route, normal to its top ``above`` (m) off it, rolled ±``roll_deg`` in turn about
    the sensor's x axis (the route's direction: the wrist singularity's lost axis)."""
    route, poses = dome.route, []
    for k, i in enumerate(range(0, len(route.points), every)):
        frame = frame_with_axis(route.normals[i], [1.0, 0.0, 0.0]) @ rot_x(math.radians(roll_deg * (-1) ** k))
        poses.append(pose_from_matrix(route.points[i] + above * frame[:, 2], frame))
    return poses


def test_the_wrist_twin_puts_the_tool_at_the_same_pose(dome_arm) -> None:
    _, arm = dome_arm
    model = arm.model
    data = mujoco.MjData(model)
    joints = np.radians([5.0, -40.0, 110.0, 30.0, 12.0, -70.0])
    tips = []
    for q in (joints, wrist_twin(joints, joints[-1])):
        data.qpos[arm._qpos] = q
        mujoco.mj_kinematics(model, data)
        tips.append((data.site_xpos[arm._tip].copy(), data.site_xmat[arm._tip].copy()))
    twin = wrist_twin(joints, joints[-1])
    assert math.degrees(twin[WRIST_ROLL]) == pytest.approx(30.0 - 180.0)
    assert twin[WRIST_PITCH] == pytest.approx(-joints[WRIST_PITCH])
    np.testing.assert_allclose(tips[0][0], tips[1][0], atol=1e-12)
    np.testing.assert_allclose(tips[0][1], tips[1][1], atol=1e-12)


def test_taps_across_the_wrist_singularity_with_a_small_roll_stay_reachable(dome_arm) -> None:
    dome, arm = dome_arm
    poses = rolled_route_poses(dome, roll_deg=1.5, above=4 * MM)
    crossed = []
    for pose in poses:  # each raises SafetyLimitError ("wrist_roll at its limit") on the twin branch
        arm.move_to(pose)
        crossed.append(arm.joints[WRIST_PITCH])
        assert abs(arm.joints[WRIST_ROLL]) <= math.pi / 2 + 1e-6
        assert np.linalg.norm(np.array([arm.pose.x, arm.pose.y, arm.pose.z]) - [pose.x, pose.y, pose.z]) < 0.05 * MM
    assert min(crossed) < 0 < max(crossed)  # the route took the wrist through its singularity


def test_a_stream_through_the_wrist_singularity_holds_the_wrist_roll(dome_arm) -> None:
    dome, arm = dome_arm
    route = dome.route
    poses = [pose_from_matrix(route.points[i] + 3 * MM * frame[:, 2], frame) for i in range(30, 62)
             for frame in [frame_with_axis(route.normals[i], [1.0, 0.0, 0.0]) @ rot_x(math.radians(0.5))]]
    arm.move_to(poses[0])
    rolls, pitches = [arm.joints[WRIST_ROLL]], [arm.joints[WRIST_PITCH]]
    for pose in poses[1:]:  # one waypoint per frame interval, 0.5 mm apart
        for _ in arm.move_linear(pose, 1.0 / arm.frame_rate):
            pass
        rolls.append(arm.joints[WRIST_ROLL])
        pitches.append(arm.joints[WRIST_PITCH])
    assert min(pitches) < 0 < max(pitches)  # through the singularity
    # the exact solution swings the roll round to the twin branch (±180°), faster than its servo follows
    assert np.abs(np.degrees(rolls)).max() < 30.0
