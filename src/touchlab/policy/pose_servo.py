"""The pose servo: PI control of the perceived contact pose towards a target pose in the sensor frame, plus
a step along the surface or edge (Lepora & Lloyd 2021's pose-based tactile servoing, in touchlab's terms).

The target pose relative to the surface: ``setpoint_depth_mm`` below it along its normal, the sensor's
axis along the normal (zero tilt) and, on a 3-D edge, ``setpoint_offset_mm`` across it with the sensor's
x axis along the edge normal turned by ``setpoint_yaw_deg``. Each contact's error from it is corrected
by a proportional gain and an integral gain (the integral takes out a steady error such as an arm's
contact compliance holding it short), from the surface point and frame the perception reports.
The step goes ``step_mm`` along the route's heading (surface) or along the perceived edge (edge) from where
the contact was aimed (a robot the contact drags behind its command, an arm sliding with friction, still
advances a whole step), with the turn of the surface (and edge) between the last two contacts carried on to the next one
(``predict_turn``), so a curved surface is met square rather than one step late.
"""
from __future__ import annotations

import math

import numpy as np

from touchlab.convention import sim_tilt
from touchlab.errors import TouchlabError
from touchlab.policy.base import Decision
from touchlab.policy.pose import PoseObservation, PosePolicy
from touchlab.pose3d import (axis_angle, frame_with_axis, normal_in_sensor, pose_from_matrix, position, rotate,
                             rotation_matrix, rotation_vector)
from touchlab.validate import check_number

MM = 1e-3
SURFACE_COLUMNS = ("pose_z", "pose_Rx", "pose_Ry")
EDGE_COLUMNS = (*SURFACE_COLUMNS, "pose_x", "pose_Rz")


def _log_rotation(rotation: np.ndarray) -> np.ndarray:
    """The rotation vector (axis × angle, rad) of a rotation matrix."""
    cosine = float(np.clip((np.trace(rotation) - 1.0) / 2.0, -1.0, 1.0))
    angle = math.acos(cosine)
    if angle < 1e-9:
        return np.zeros(3)
    axis = np.array([rotation[2, 1] - rotation[1, 2], rotation[0, 2] - rotation[2, 0], rotation[1, 0] - rotation[0, 1]])
    return axis / (2.0 * math.sin(angle)) * angle


class PoseServoPolicy(PosePolicy):
    """PI control of depth, tilt and (on an edge) offset and yaw, then a step along the surface or edge."""

    def __init__(self, setpoint_depth_mm: float = 2.0, setpoint_offset_mm: float = 0.0, setpoint_yaw_deg: float = 0.0,
                 step_mm: float = 3.0, gain_depth: float = 1.0, gain_tilt: float = 1.0, gain_offset: float = 1.0,
                 gain_yaw: float = 1.0, integral_depth: float = 1.0, integral_tilt: float = 0.0,
                 integral_offset: float = 0.0, predict_turn: bool = True, max_turn_deg: float = 20.0,
                 depth_min_mm: float = 0.5, depth_max_mm: float = 5.5, name: str = "pose_servo") -> None:
        self.name = name
        key = f"policy {name}: "
        self._depth = check_number(key + "setpoint_depth_mm", setpoint_depth_mm, 0, 10, open_lo=True) * MM
        self._offset = check_number(key + "setpoint_offset_mm", setpoint_offset_mm, -20, 20) * MM
        self._yaw = math.radians(check_number(key + "setpoint_yaw_deg", setpoint_yaw_deg, -90, 90))
        self.step = check_number(key + "step_mm", step_mm, 0, 50, open_lo=True) * MM
        self.gains = {gain: check_number(key + gain, value, 0, 2, open_lo=True) for gain, value in
                      {"gain_depth": gain_depth, "gain_tilt": gain_tilt, "gain_offset": gain_offset,
                       "gain_yaw": gain_yaw}.items()}
        self.integrals = {gain: check_number(key + gain, value, 0, 1) for gain, value in
                          {"integral_depth": integral_depth, "integral_tilt": integral_tilt,
                           "integral_offset": integral_offset}.items()}
        self.predict_turn = bool(predict_turn)
        self.max_turn = math.radians(check_number(key + "max_turn_deg", max_turn_deg, 0, 90))
        self.depth_min = check_number(key + "depth_min_mm", depth_min_mm, 0) * MM
        self.depth_max = check_number(key + "depth_max_mm", depth_max_mm, depth_min_mm) * MM
        self.reset()

    @property
    def nominal_step(self) -> float:
        return self.step

    @property
    def setpoint_depth(self) -> float:
        return self._depth

    @property
    def setpoint_offset(self) -> float:
        return self._offset

    @property
    def setpoint_yaw(self) -> float:
        return self._yaw

    def reset(self) -> None:
        """Forget the integrals and the last contact's surface frame."""
        self._sum_depth, self._sum_offset, self._sum_tilt = 0.0, 0.0, np.zeros(3)
        self._last: tuple[np.ndarray, np.ndarray] | None = None  # the last reference point and surface frame

    def decide_pose(self, observation: PoseObservation) -> Decision:
        """The next contact: the perceived surface point stepped along the way, pressed to the corrected depth,
        the sensor turned towards the (predicted) normal and, on an edge, the edge normal."""
        edge = observation.follow_kind == "edge"
        estimate = observation.estimate
        missing = [c for c in (EDGE_COLUMNS if edge else SURFACE_COLUMNS) if c not in estimate.values]
        if missing:
            raise TouchlabError(f"policy {self.name}: the perception reads no {', '.join(missing)}, which following a "
                                f"3-D {observation.follow_kind} needs; use perception=pose_oracle or a pose model "
                                f"trained with task={'edge_5d' if edge else 'surface_3d'}")
        pose = observation.pose
        rotation, tip = rotation_matrix(pose), position(pose)
        depth = estimate.get("pose_z")
        normal = rotation @ normal_in_sensor(*sim_tilt(estimate.get("pose_Rx"), estimate.get("pose_Ry")))
        surface_point = tip + depth * normal
        if edge:
            offset, yaw = estimate.get("pose_x"), estimate.get("pose_Rz")
            across = axis_angle(normal, -yaw) @ frame_with_axis(normal, rotation[:, 0])[:, 0]
            reference = surface_point - offset * across
        else:
            heading = rotation[:, 0] if observation.heading is None else np.asarray(observation.heading, dtype=float)
            across = frame_with_axis(normal, heading)[:, 0]  # on a surface only the normal's turn is predicted
            reference = surface_point
        frame = frame_with_axis(normal, across)
        turn = self._turn(reference, frame, whole_frame=edge)
        self._last = (reference, frame)
        next_normal, next_across = rotate(normal, turn), rotate(across, turn)
        mid_normal = normal + next_normal
        mid_normal /= np.linalg.norm(mid_normal)
        if edge:
            way = np.cross(mid_normal, across + next_across)
        else:
            way = heading - np.dot(heading, mid_normal) * mid_normal
        if np.linalg.norm(way) < 1e-9:
            raise TouchlabError(f"policy {self.name}: the heading lies along the surface normal; no way to step")
        way = way / np.linalg.norm(way)
        lag = float(np.dot(position(observation.target) - tip, way)) if observation.target is not None else 0.0
        ahead = reference + (self.step + max(lag, 0.0)) * way  # the step goes on from where the contact was aimed

        depth_error = self._depth - depth
        self._sum_depth += depth_error
        pressed = depth + self.gains["gain_depth"] * depth_error + self.integrals["integral_depth"] * self._sum_depth
        pressed = float(np.clip(pressed, self.depth_min, self.depth_max))
        tilt = rotation_vector(normal, rotation[:, 2])  # from the normal to the sensor's axis
        self._sum_tilt = self._sum_tilt + tilt
        axis = rotate(next_normal, (1.0 - self.gains["gain_tilt"]) * tilt
                      - self.integrals["integral_tilt"] * self._sum_tilt)
        if edge:
            offset_error = self._offset - offset
            self._sum_offset += offset_error
            held = offset + self.gains["gain_offset"] * offset_error + self.integrals["integral_offset"] * self._sum_offset
            ahead = ahead + held * next_across
            turned = yaw + self.gains["gain_yaw"] * (self._yaw - yaw)
            x_axis = axis_angle(axis, turned) @ frame_with_axis(axis, next_across)[:, 0]
        else:  # the x axis the contact was aimed with: a lagging arm's yaw error does not wind up
            x_axis = rotation_matrix(observation.target or pose)[:, 0]
        target = pose_from_matrix(ahead - pressed * axis, frame_with_axis(axis, x_axis), pose.yaw)
        return Decision(target)

    def _turn(self, reference: np.ndarray, frame: np.ndarray, whole_frame: bool) -> np.ndarray:
        """The rotation vector by which the surface frame (``whole_frame``; else its normal alone) turned per step
        between the last two contacts, scaled to one ``step_mm`` and capped at ``max_turn_deg`` (zeros without
        ``predict_turn`` or an earlier contact)."""
        if not self.predict_turn or self._last is None:
            return np.zeros(3)
        last_reference, last_frame = self._last
        travelled = float(np.linalg.norm(reference - last_reference))
        if travelled < 0.1 * self.step:
            return np.zeros(3)
        turned = _log_rotation(frame @ last_frame.T) if whole_frame else rotation_vector(last_frame[:, 2], frame[:, 2])
        turn = turned * (self.step / travelled)
        angle = float(np.linalg.norm(turn))
        return turn if angle <= self.max_turn else turn * (self.max_turn / angle)
