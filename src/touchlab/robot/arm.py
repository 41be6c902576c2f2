"""``robot=arm``: a 6-DoF arm in MuJoCo carrying the sensor, driven to each pose by inverse kinematics.

The joint targets come from ``mink`` (:mod:`touchlab.robot.arm_ik`: differential IK on the arm's MuJoCo
model, joint limits as constraints of its QP), iterated to convergence from the current setpoint.
Near the wrist singularity (the tool in line with the forearm) a pose turned a little about the
wrist's lost axis needs the wrist roll swung through up to 180°: a point-to-point move takes the
wrist configuration whose roll is within ±90° (:func:`~touchlab.robot.arm_model.wrist_twin`, the same
tool pose), and a streamed move holds the wrist roll, giving up at most ``singular_tolerance_deg``
of orientation about that axis, rather than swing it faster than its servo follows. A target the IK cannot
reach within ``ik_tolerance_mm``/``ik_tolerance_deg`` (outside the reach, past a joint limit) is
refused with :class:`SafetyLimitError` before the arm moves, like the workspace box and depth limit
it shares with the mocap robot. The joints then follow their targets as a real controller makes
them: a trajectory interpolated at the physics rate, clipped to each joint's speed limit, tracked by
position servos (``kp`` × ``servo_gain``, ``dampratio`` < 1) stepped at the physics rate, so the
sensor arrives late and overshoots a little. The arm is mounted in the world's MuJoCo model
(:meth:`~touchlab.world.World.mount`) with the pad as a collision sphere on its tool, so pressing
into the object pushes back on the joints: a tap ends short of its commanded depth by what the
servos give under the contact force (less with a stiffer ``servo_gain``). After every frame interval
the world's sensor body is put at the arm's actual pad tip, so a sensor sharing the world renders
where the arm really is, and the frames are paired with that pose (``frame_pose``).
"""
from __future__ import annotations

import math
from collections.abc import Iterator, Sequence

import mujoco
import numpy as np

from touchlab.errors import SafetyLimitError, TouchlabError
from touchlab.pose import Pose, wrap_angle
from touchlab.pose3d import pose_from_matrix
from touchlab.robot.arm_ik import TIP, ArmIK, IKResult
from touchlab.robot.arm_model import JOINTS, TOOL_BODY, WRIST_ROLL, arm_mjcf, wrist_twin
from touchlab.robot.sim import SimRobot
from touchlab.validate import check_number
from touchlab.world import World

MM = 1e-3
PREFIX = "arm/"  # the arm's names in the world's model
#: Joint angles (rad) from which the first IK starts: elbow up, the sensor pointing down.
ELBOW_UP = np.array([0.0, -0.6, 1.6, 0.0, 0.6, 0.0])


class ArmRobot(SimRobot):
    """Moves the sensor of ``world`` with a simulated 6-DoF arm; keys are those of ``conf/robot/arm.yaml``."""

    def __init__(self, world: World, frame_rate_hz: float = 30.0, max_depth_mm: float = 6.0,
                 workspace_mm: Sequence[float] = (-200, 200, -200, 200, -20, 200),
                 base_mm: Sequence[float] = (-450.0, 0.0, 0.0), tool_length_mm: float = 150.0,
                 dampratio: float = 0.6, physics_rate_hz: float = 1000.0, ik_tolerance_mm: float = 0.01,
                 ik_tolerance_deg: float = 0.01, ik_iterations: int = 200, settle_tolerance_mm: float = 0.01,
                 settle_timeout_s: float = 3.0, servo_gain: float = 1.0, singular_tolerance_deg: float = 3.0,
                 name: str = "arm") -> None:
        super().__init__(world, frame_rate_hz, max_depth_mm, workspace_mm, name)
        if len(base_mm) != 3:
            raise TouchlabError(f"robot key base_mm={list(base_mm)!r} must be [x, y, z]")
        tool = check_number("robot key tool_length_mm", tool_length_mm, 40, 400) * MM
        ratio = check_number("robot key dampratio", dampratio, 0, 2, open_lo=True)
        gain = check_number("robot key servo_gain", servo_gain, 0, 100, open_lo=True)
        rate = check_number("robot key physics_rate_hz", physics_rate_hz, 4 * self.frame_rate, 20000)
        self.ik_tolerance = check_number("robot key ik_tolerance_mm", ik_tolerance_mm, 0, 5, open_lo=True) * MM
        self.ik_tolerance_angle = math.radians(
            check_number("robot key ik_tolerance_deg", ik_tolerance_deg, 0, 5, open_lo=True))
        self.ik_iterations = int(check_number("robot key ik_iterations", ik_iterations, 1, 10000, integer=True))
        self.singular_tolerance = math.radians(
            check_number("robot key singular_tolerance_deg", singular_tolerance_deg, 0, 5))
        self.settle_tolerance = check_number("robot key settle_tolerance_mm", settle_tolerance_mm, 0, 5,
                                             open_lo=True) * MM
        self.settle_timeout = check_number("robot key settle_timeout_s", settle_timeout_s, 0, 60, open_lo=True)
        xml = arm_mjcf([float(v) * MM for v in base_mm], tool, ratio, 1.0 / rate, gain)
        kinematics = mujoco.MjModel.from_xml_string(xml)  # the arm alone, for the IK
        world.mount(mujoco.MjSpec.from_string(xml), TOOL_BODY, PREFIX)
        self.joint_names = [joint[0] for joint in JOINTS]
        self._qpos = np.array([self.model.joint(PREFIX + n).qposadr[0] for n in self.joint_names])
        self._qvel = np.array([self.model.joint(PREFIX + n).dofadr[0] for n in self.joint_names])
        self._ctrl = np.array([self.model.actuator(PREFIX + n).id for n in self.joint_names])
        self._tip = self.model.site(PREFIX + TIP).id
        self.joint_range = kinematics.jnt_range.copy()
        self.max_speed = np.radians([joint[4] for joint in JOINTS])
        self.steps_per_frame = max(1, int(round(rate / self.frame_rate)))
        self._ik = ArmIK(kinematics, self.ik_iterations, self.ik_tolerance, self.ik_tolerance_angle)
        self._commanded = world.sensor_pose
        self._held_roll: float | None = None  # the wrist roll a streamed move holds near the singularity (rad)
        self._setpoint = self._solve(ELBOW_UP, self._commanded)
        self.data.qpos[self._qpos] = self._setpoint
        self.data.ctrl[self._ctrl] = self._setpoint
        mujoco.mj_forward(self.model, self.data)
        self._show()

    @property
    def model(self) -> mujoco.MjModel:
        """The world's MuJoCo model, which holds the arm (its names prefixed ``arm/``)."""
        return self.world.model

    @property
    def data(self) -> mujoco.MjData:
        """The world's MuJoCo state: the arm's joints, the contact with the object."""
        return self.world.data

    @property
    def joints(self) -> np.ndarray:
        """The arm's joint angles now (rad), base to flange."""
        return self.data.qpos[self._qpos].copy()

    @property
    def contact_torques(self) -> np.ndarray:
        """The torques (N·m) the contact with the object puts on each joint now, base to flange."""
        return self.data.qfrc_constraint[self._qvel].copy()

    @property
    def commanded_pose(self) -> Pose:
        """The last pose sent to the controller (where the arm is going, not where it is)."""
        return self._commanded

    @property
    def time(self) -> float:
        """Simulated time (s) since the arm was built."""
        return float(self.data.time)

    @property
    def pose(self) -> Pose:
        """The pad tip's actual pose: where the joints are now, not where they were sent."""
        return pose_from_matrix(self.data.site_xpos[self._tip], self.data.site_xmat[self._tip].reshape(3, 3),
                                self._commanded.yaw)

    def _solve(self, start: np.ndarray, pose: Pose) -> np.ndarray:
        """Joint angles putting the tip at ``pose``, by IK from ``start``; SafetyLimitError if none within tolerance."""
        result = self._ik.solve(start, pose)
        if result.position_error <= self.ik_tolerance and result.angle_error <= self.ik_tolerance_angle:
            return result.joints
        raise self._unreachable(pose, result)

    def _unreachable(self, pose: Pose, result: IKResult) -> SafetyLimitError:
        """The refusal of a pose the IK ended ``result`` away from, naming any joint at its limit."""
        at_limit = [name for name, value, (lo, hi) in zip(self.joint_names, result.joints, self.joint_range)
                    if min(value - lo, hi - value) < math.radians(1.0)]
        why = f"joint{'s' if len(at_limit) > 1 else ''} {', '.join(at_limit)} at {'their' if len(at_limit) > 1 else 'its'} limit" \
            if at_limit else "outside the arm's reach"
        return SafetyLimitError(
            f"robot={self.name} cannot reach {_describe(pose)}: inverse kinematics ended "
            f"{result.position_error / MM:.2f} mm and {math.degrees(result.angle_error):.2f} deg away ({why}); "
            "move the object or the arm's base (robot key base_mm), or keep the poses inside the workspace"
        )

    def check(self, pose: Pose) -> None:
        """Refuse a pose outside the workspace box, deeper than ``max_depth_mm`` or that the IK cannot reach
        (by a point-to-point move, as :meth:`move_to` goes there)."""
        self._point_to_point_goal(pose)

    def _joints_for(self, pose: Pose, start: np.ndarray) -> np.ndarray:
        """Joint targets for ``pose`` streamed on one frame interval after ``start``: the IK's exact solution or,
        where that turns a joint faster than its speed limit (the wrist roll swinging through its singularity),
        the solution with the wrist roll held where it was when the swing began, if that misses the pose's
        orientation by no more than ``singular_tolerance_deg`` (about the wrist's lost axis) and its position
        by no more than ``ik_tolerance_mm``.

        Passing the wrist singularity turned a little about the lost axis, the exact solution swings the
        wrist roll and the flange through up to 180° against each other; the servos cannot follow that within a
        frame or two, and the tool, pressed on the object, turns and slides meanwhile; the exact solution also
        leaves the wrist on the branch whose roll sits at its ±180° limit.
        """
        SimRobot.check(self, pose)
        exact = self._ik.solve(start, pose)
        reached = exact.position_error <= self.ik_tolerance and exact.angle_error <= self.ik_tolerance_angle
        if reached and np.all(np.abs(exact.joints - start) <= self.max_speed / self.frame_rate):
            self._held_roll = None
            return exact.joints
        roll = float(start[WRIST_ROLL]) if self._held_roll is None else self._held_roll
        held = self._ik.solve(start, pose, wrist_roll=roll)
        if held.position_error <= self.ik_tolerance and held.angle_error <= self.singular_tolerance:
            self._held_roll = roll
            return held.joints
        self._held_roll = None
        if not reached:
            raise self._unreachable(pose, exact)
        return exact.joints

    def _point_to_point_goal(self, pose: Pose) -> np.ndarray:
        """Joint targets for a point-to-point move to ``pose``: the wrist on its branch with the roll within ±90°
        (its whole ±180° range left either way), found by IK from the setpoint or, where that ends against a
        joint limit, from the setpoint's wrist twin; the flange roll taken into [−π, π) (see :meth:`move_to`)."""
        SimRobot.check(self, pose)
        try:
            goal = self._solve(self._setpoint, pose)
        except SafetyLimitError as refusal:
            twin = wrist_twin(self._setpoint, self._setpoint[-1])
            if not self._within_limits(twin):
                raise
            try:
                goal = self._solve(twin, pose)
            except SafetyLimitError:
                raise refusal from None
        if abs(goal[WRIST_ROLL]) > math.pi / 2:
            goal = wrist_twin(goal, 0.0)
        goal[-1] = float(wrap_angle(goal[-1]))
        return goal

    def _within_limits(self, joints: np.ndarray) -> bool:
        """Whether every joint angle is inside its range."""
        return bool(np.all((joints >= self.joint_range[:, 0]) & (joints <= self.joint_range[:, 1])))

    def move_to(self, pose: Pose) -> None:
        """Go to ``pose`` and wait there until the tip has settled within ``settle_tolerance_mm``.

        A point-to-point move also unwinds the wrist: of the flange roll angles that give the same
        pose (2π apart) it takes the one in [−π, π), so streamed moves (a slide turning round a
        contour) have at least 220° of the flange's ±400° left either way (a slide that turns
        further without a point-to-point move is refused when it reaches the limit), and of the two
        wrist configurations (:func:`~touchlab.robot.arm_model.wrist_twin`) the one with the wrist
        roll within ±90°.
        """
        goal = self._point_to_point_goal(pose)
        self._commanded, self._held_roll = pose, None
        self._track(goal, self.steps_per_frame)
        for _ in range(int(math.ceil(self.settle_timeout * self.frame_rate))):
            if self._settled(goal):
                break
            self._track(goal, self.steps_per_frame)
        self._show()
        if not self._settled(goal):
            raise TouchlabError(f"robot={self.name} did not settle at {_describe(pose)} within "
                                f"settle_timeout_s={self.settle_timeout:g} (settle_tolerance_mm="
                                f"{self.settle_tolerance / MM:g}); raise the timeout or the tolerance")

    def _settled(self, goal: np.ndarray) -> bool:
        """The tip moving less than ``settle_tolerance_mm`` per frame, and within that of the commanded pose (plus
        the IK's ``ik_tolerance_mm``) unless pressed against the object (where the contact holds it short)."""
        commanded = self._commanded
        error = np.linalg.norm(self.data.site_xpos[self._tip] - [commanded.x, commanded.y, commanded.z])
        still = np.abs(self.data.qvel[self._qvel]).max() <= self.settle_tolerance * self.frame_rate
        return bool(np.allclose(self._setpoint, goal) and still
                    and (error <= self.settle_tolerance + self.ik_tolerance or self.world.pad_force() > 0))

    def move_linear(self, target: Pose, duration: float) -> Iterator[Pose]:
        """Stream the straight line to ``target`` to the controller, one waypoint per frame interval.

        Every waypoint's joint targets are solved (and every waypoint checked) before the arm moves;
        each frame then comes one frame interval after its waypoint was sent, wherever the arm has got to.
        """
        start = self._commanded
        steps = max(1, int(round(duration * self.frame_rate)))
        waypoints, joints, q = [], [], self._setpoint
        for k in range(1, steps + 1):
            pose = start.interpolate(target, k / steps)
            q = self._joints_for(pose, q)
            waypoints.append(pose)
            joints.append(q)
        return self._stream(waypoints, joints)

    def _stream(self, waypoints: list[Pose], joints: list[np.ndarray]) -> Iterator[Pose]:
        for pose, goal in zip(waypoints, joints):
            self._commanded = pose
            self._track(goal, self.steps_per_frame)
            self._show()
            yield pose

    def _track(self, goal: np.ndarray, steps: int) -> None:
        """``steps`` physics steps towards ``goal``: the setpoint ramps there over them, no faster than each joint's speed limit."""
        dt = self.model.opt.timestep
        begin = self._setpoint.copy()
        for k in range(1, steps + 1):
            wanted = begin + (goal - begin) * (k / steps)
            self._setpoint = self._setpoint + np.clip(wanted - self._setpoint, -self.max_speed * dt,
                                                      self.max_speed * dt)
            self.data.ctrl[self._ctrl] = self._setpoint
            mujoco.mj_step(self.model, self.data)

    def _show(self) -> None:
        """Put the world's sensor body where the arm's tip is now (after the last step's integration), for
        the sensor to render."""
        mujoco.mj_kinematics(self.model, self.data)
        self.world.set_sensor_pose(self.pose)


def _describe(pose: Pose) -> str:
    return (f"x={pose.x / MM:.1f} y={pose.y / MM:.1f} z={pose.z / MM:.1f} mm, roll={math.degrees(pose.roll):.1f} "
            f"pitch={math.degrees(pose.pitch):.1f} yaw={math.degrees(pose.yaw):.1f} deg")
