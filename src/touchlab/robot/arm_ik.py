"""Inverse kinematics of ``robot=arm`` (``mink`` on the arm's MuJoCo model): exact, or with the wrist roll held.

:meth:`ArmIK.solve` iterates mink's differential IK (joint limits as constraints of its QP) from a
start configuration towards a tip pose, each Gauss-Newton step turning no joint more than 20° and
halved until the error falls: near the wrist singularity (wrist pitch 0, wrist and flange roll
aligned) a full step overshoots the ill-conditioned wrist roll by up to 180°, and the plain
iteration cycles there or sticks at the roll's limit.
Given a ``wrist_roll`` to hold, it adds a cost on moving the wrist roll from it: near the singularity
the pose is then met but for a small turn about the wrist's lost axis (what an industrial
controller's wrist-singularity mode, ABB's ``SingArea\\Wrist``, gives up), instead of a wrist
roll swung faster than its servo follows.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import mink
import mujoco
import numpy as np

from touchlab.pose import Pose
from touchlab.robot.arm_model import WRIST_ROLL

TIP = "tip"
#: Halvings of an IK step tried before the IK counts as stuck (the last is 2⁻¹¹ of the step).
HALVINGS = 12
#: The largest joint turn (rad) of one IK step: near the singularity the Gauss-Newton step turns the wrist roll
#: by up to 180° at once, onto its limit, where the iteration sticks.
MAX_STEP = math.radians(20.0)
#: Cost c (per rad) of turning the wrist roll from where it is held, against 1 per rad of tool orientation
#: error: at wrist pitch θ a turn e about the lost axis is met by turning the roll θ·e/(θ² + c²) and leaves
#: e·c²/(θ² + c²) of it, half of it where |θ| = 5°, under 6 % beyond 20°.
HOLD_COST = math.tan(math.radians(5.0))
#: Cost per metre of tip position error when the wrist roll is held: 1 µm weighs as 0.6° of orientation, so the
#: held solution gives up orientation (about the lost axis), not position.
HELD_POSITION_COST = 1e4


@dataclass(frozen=True)
class IKResult:
    """Joint angles (rad) and how far their tip is from the target: position (m) and rotation (rad)."""

    joints: np.ndarray
    position_error: float
    angle_error: float


class ArmIK:
    """Differential IK on the arm's own model (``kinematics``: the arm alone) to the site ``tip``."""

    def __init__(self, kinematics: mujoco.MjModel, iterations: int, tolerance: float, tolerance_angle: float) -> None:
        self.iterations, self.tolerance, self.tolerance_angle = iterations, tolerance, tolerance_angle
        self.configuration = mink.Configuration(kinematics)
        self.frame = mink.FrameTask(TIP, "site", position_cost=1.0, orientation_cost=1.0)
        self.held_frame = mink.FrameTask(TIP, "site", position_cost=HELD_POSITION_COST, orientation_cost=1.0)
        cost = np.zeros(kinematics.nv)
        cost[WRIST_ROLL] = HOLD_COST
        self.wrist = mink.PostureTask(kinematics, cost=cost)
        self.limits = [mink.ConfigurationLimit(kinematics)]

    def solve(self, start: np.ndarray, pose: Pose, wrist_roll: float | None = None) -> IKResult:
        """Joint angles for ``pose`` from ``start``: iterated until within ``tolerance`` (m) and
        ``tolerance_angle`` (rad), no step lowers the error (a joint limit, the edge of the reach or the balance
        with a held ``wrist_roll``, rad: the wrist roll costing ``HOLD_COST`` per rad away from it), or
        ``iterations`` are done."""
        start = np.asarray(start, dtype=float)
        self.configuration.update(start)
        target = mink.SE3.from_rotation_and_translation(mink.SO3(wxyz=pose.quaternion()),
                                                        np.array([pose.x, pose.y, pose.z]))
        held = None if wrist_roll is None else start.copy()
        frame = self.frame if held is None else self.held_frame
        frame.set_target(target)
        tasks: list[mink.Task] = [frame]
        if held is not None:
            held[WRIST_ROLL] = wrist_roll
            self.wrist.set_target(held)
            tasks.append(self.wrist)
        for _ in range(self.iterations):
            position_error, angle_error = self.error(target)
            if position_error <= self.tolerance and angle_error <= self.tolerance_angle:
                break
            velocity = mink.solve_ik(self.configuration, tasks, 1.0, "daqp", damping=1e-9, limits=self.limits)
            if not self._step_down(velocity, target, held):
                break
        position_error, angle_error = self.error(target)
        return IKResult(self.configuration.q.copy(), position_error, angle_error)

    def _step_down(self, velocity: np.ndarray, target: mink.SE3, held: np.ndarray | None) -> bool:
        """Take the step ``velocity`` (scaled to turn no joint more than ``MAX_STEP``), halved until the cost falls
        (the squared position and rotation error, m² and rad², weighted as the held solve weighs them when
        ``held``); False, the configuration unchanged, if no step of ``HALVINGS`` halvings does."""
        begin = self.configuration.q.copy()
        cost = self._cost(target, held)
        largest = float(np.abs(velocity).max())
        if largest > MAX_STEP:
            velocity = velocity * (MAX_STEP / largest)
        for halving in range(HALVINGS):
            self.configuration.integrate_inplace(velocity, 0.5 ** halving)
            if self._cost(target, held) < cost:
                return True
            self.configuration.update(begin)
        return False

    def _cost(self, target: mink.SE3, held: np.ndarray | None) -> float:
        position_error, angle_error = self.error(target)
        if held is None:
            return position_error ** 2 + angle_error ** 2
        return ((HELD_POSITION_COST * position_error) ** 2 + angle_error ** 2
                + (HOLD_COST * (self.configuration.q[WRIST_ROLL] - held[WRIST_ROLL])) ** 2)

    def error(self, target: mink.SE3) -> tuple[float, float]:
        """Position (m) and rotation (rad) error of the current configuration's tip from ``target``."""
        tip = self.configuration.get_transform_frame_to_world(TIP, "site")
        offset = target.inverse() @ tip
        return float(np.linalg.norm(tip.translation() - target.translation())), \
            float(np.linalg.norm(offset.rotation().log()))
