"""``touchlab/SurfaceFollow-v0``: 3-D surface and edge following as a Gymnasium environment for learned policies.

The task of :mod:`touchlab.follow3d` with the pose servo's perception and decisions handed to an agent:
each step the sensor makes a contact (the experiment's 3-D motion: ``tap3d`` or ``slide3d``) and the agent
sees the tactile image; its action corrects the contact in the sensor frame (deeper along the axis,
tilted about the sensor's x and y and, on an edge, moved across it and turned about the axis) before
the fixed ``step_mm`` along the route (surface) or along the sensor's y axis (edge: the edge's tangent
when the sensor faces the edge normal). The configs are the follow job's: ``conf/follow.yaml`` with a
3-D experiment (``+experiment=surface_dome`` unless the overrides name one), so the object, robot,
sensor, motion and the pose policy's set-points are the ones ``touchlab follow`` uses; the truth along
the route (:class:`~touchlab.follow3d.RouteTracker`) and the stop rules are the follow loop's own.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from omegaconf import DictConfig, open_dict

from touchlab.config import check_overrides, compose
from touchlab.envs.contact_env import ContactFollowEnv, with_channels
from touchlab.errors import SafetyLimitError, TouchlabError
from touchlab.follow3d import Follow3DSettings, RouteTracker, default_max_steps, start_pose_3d, stop_reason
from touchlab.follow_plugins import build_motion
from touchlab.object.surface import SurfaceObject
from touchlab.perception.pose_oracle import ContactTruth
from touchlab.plugins import build_kind
from touchlab.policy.pose import PosePolicy
from touchlab.pose import Pose
from touchlab.pose3d import axis_angle, frame_with_axis, pose_from_matrix, position, rotate, rotation_matrix
from touchlab.rig import build_rig
from touchlab.schema import check_config

MM = 1e-3
DEFAULT_EXPERIMENT = "surface_dome"


def surface_env_config(overrides: Sequence[str] = ()) -> DictConfig:
    """``conf/follow.yaml`` with ``+experiment=surface_dome`` (unless ``overrides`` name an experiment) and
    ``overrides``, checked as ``touchlab follow`` checks them."""
    overrides = list(overrides)
    if not any(o.lstrip("+").split("=")[0] == "experiment" for o in overrides):
        overrides.insert(0, f"+experiment={DEFAULT_EXPERIMENT}")
    check_overrides("follow", overrides)
    cfg = compose("follow", overrides)
    with open_dict(cfg):
        del cfg["hydra"]
    check_config("follow", cfg)
    return cfg


def plan_in_sensor_frame(pose: Pose, correction: np.ndarray, step: float, heading: np.ndarray | None) -> Pose:
    """The next contact: tilt by the rotation vector (``correction[1:3]``, rad, about the sensor's x and y), turn
    about the new axis by ``correction[4]`` (rad), press ``correction[0]`` (m) further along it, move
    ``correction[3]`` (m) along the new x axis and ``step`` along ``heading`` (None: the sensor's new y axis),
    both in the plane across the new axis."""
    rotation = rotation_matrix(pose)
    tilt = rotation @ np.array([correction[1], correction[2], 0.0])
    axis = rotate(rotation[:, 2], tilt)
    x_axis = axis_angle(axis, float(correction[4])) @ rotate(rotation[:, 0], tilt)
    frame = frame_with_axis(axis, x_axis)
    way = frame[:, 1] if heading is None else np.asarray(heading, dtype=float)
    way = way - np.dot(way, axis) * axis
    way = way / max(float(np.linalg.norm(way)), 1e-12)
    tip = position(pose) - float(correction[0]) * axis + float(correction[3]) * frame[:, 0] + step * way
    return pose_from_matrix(tip, frame, pose.yaw)


class SurfaceFollowEnv(ContactFollowEnv):
    """Follow a 3-D object's surface route or 3-D edge, one contact per step.

    * Observation: the contact's tactile image, uint8 ``[H, W, C]``; with ``observe_pose`` a Dict of that
      ``image`` and the sensor ``pose`` ``[x, y, z (m), axis x, y, z, cos yaw, sin yaw]``.
    * Action: ``[-1, 1]^3`` on a surface, ``[-1, 1]^5`` on an edge: (press deeper by ``max_depth_mm``, tilt
      about the sensor's x and y by ``max_tilt_deg``[, move along its x by ``max_offset_step_mm``, turn by
      ``max_yaw_deg``]), then ``step_mm`` along the way (:func:`plan_in_sensor_frame`).
    * Reward: ``progress`` × arc length advanced / step − ``depth`` × |depth error| / ``depth_scale_mm`` −
      ``tilt`` × tilt / ``tilt_scale_deg`` (− ``offset`` × |offset| / ``max_offset_mm`` on an edge) at the new
      contact; ``−lost`` alone when lost (or a move the robot refuses, or a tilt the sensor cannot
      represent), ``+completed`` on completing.
    * Terminated on completing the route or losing it; truncated after ``max_steps`` actions.

    ``info`` holds the truth at every contact (``depth_error_mm``, ``tilt_error_deg``, ``offset_mm``,
    ``yaw_error_deg``, ``progress_mm``), ``is_success`` and the stop ``reason``.
    """

    def __init__(self, overrides: Sequence[str] = (), observe_pose: bool = False, render_mode: str | None = None,
                 max_depth_mm: float = 2.0, max_tilt_deg: float = 10.0, max_offset_step_mm: float = 4.0,
                 max_yaw_deg: float = 20.0, reward: dict[str, float] | None = None) -> None:
        """``overrides``: of the follow job (``+experiment=surface_dome_slide``, ``robot=arm``); the action's scales
        (``max_*``) and the reward's weights (``progress``, ``depth``, ``tilt``, ``offset``, ``lost``, ``completed``,
        ``depth_scale_mm``, ``tilt_scale_deg``)."""
        self._check_render_mode(render_mode)
        self.cfg = surface_env_config(overrides)
        self.observe_pose, self.render_mode = bool(observe_pose), render_mode
        self.weights = {"progress": 1.0, "depth": 0.5, "tilt": 0.5, "offset": 0.5, "lost": 10.0, "completed": 10.0,
                        "depth_scale_mm": 1.0, "tilt_scale_deg": 10.0}
        unknown = sorted(set(reward or {}) - set(self.weights))
        if unknown:
            raise TouchlabError(f"SurfaceFollowEnv reward keys {unknown}: not known; the keys are {sorted(self.weights)}")
        self.weights |= {k: float(v) for k, v in (reward or {}).items()}
        self.rig = build_rig(self.cfg)
        policy = build_kind("policy", self.cfg.policy)
        if not isinstance(self.rig.object, SurfaceObject) or not isinstance(policy, PosePolicy):
            self.close()
            raise TouchlabError("touchlab/SurfaceFollow-v0 needs a 3-D experiment (a SurfaceObject and a pose policy): "
                                "e.g. overrides=['+experiment=surface_dome']")
        self.surface: SurfaceObject = self.rig.object
        self.edge = self.surface.follow_kind == "edge"
        self.setpoints = (policy.setpoint_depth, policy.setpoint_offset, policy.setpoint_yaw)
        self.step_length = policy.nominal_step
        self.scales = np.array([max_depth_mm * MM, math.radians(max_tilt_deg), math.radians(max_tilt_deg),
                                max_offset_step_mm * MM, math.radians(max_yaw_deg)])
        if not np.all(np.isfinite(self.scales)) or np.any(self.scales <= 0):
            raise TouchlabError(f"SurfaceFollowEnv action scales must be positive: {self.scales.tolist()}")
        tilt = [math.radians(float(v)) for v in self.cfg.start_tilt_deg]
        route = self.surface.route
        self.settings = Follow3DSettings(
            start_offset=float(self.cfg.r_init_mm) * MM, start_tilt=(tilt[0], tilt[1]),
            max_offset=float(self.cfg.max_offset_mm) * MM, max_lift=float(self.cfg.max_lift_mm) * MM,
            max_steps=int(self.cfg.max_steps) if self.cfg.max_steps is not None else default_max_steps(
                route, self.step_length), end_tolerance=float(self.cfg.end_tolerance_mm) * MM)
        self.motion = build_motion(self.cfg)
        if not self.motion.reaches_pose:
            self.close()
            raise TouchlabError(f"motion={self.motion.name} does not reach a whole pose; use motion=tap3d or slide3d")
        self.action_space = spaces.Box(-1.0, 1.0, shape=(5 if self.edge else 3,), dtype=np.float32)
        image = spaces.Box(0, 255, shape=(*self.rig.sensor.image_shape, self.rig.sensor.channels), dtype=np.uint8)
        reach = self.settings.max_offset + 2 * self.step_length + self.settings.max_lift
        low = np.concatenate([route.points.min(axis=0) - reach, -np.ones(5)]).astype(np.float32)
        high = np.concatenate([route.points.max(axis=0) + reach, np.ones(5)]).astype(np.float32)
        pose_space = spaces.Box(low, high, dtype=np.float32)
        self.observation_space = spaces.Dict({"image": image, "pose": pose_space}) if self.observe_pose else image
        self.in_run = False
        self.tracker: RouteTracker | None = None
        self.pose: Pose | None = None
        self.image: np.ndarray | None = None
        self.steps = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        """Lift out of any contact, draw the episode's sensor noise seed, make the first contact at the route's start."""
        super().reset(seed=seed)
        if options:
            raise TouchlabError(f"reset options {sorted(options)}: SurfaceFollow-v0 takes none")
        self._finish_contact()
        self.motion.begin(self.rig.robot, self.rig.sensor, int(self.np_random.integers(2**31 - 1)))
        self.in_run = True
        self.tracker = RouteTracker(self.surface, self.step_length)
        self.steps = 0
        start = start_pose_3d(self.surface, self.settings, self.setpoints[0])
        contact = self.motion.contact(self.rig.robot, self.rig.sensor, start, 0)
        self._seen(contact.pose, contact.frames[contact.at])
        _, truth, _ = self.tracker.update(self.pose)
        return self._observation(), self._info(truth, False, "")

    def step(self, action: np.ndarray) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        if not self.in_run or self.tracker is None or self.pose is None:
            raise TouchlabError("SurfaceFollowEnv.step before reset: call env.reset() first")
        a = np.clip(np.asarray(action, dtype=np.float32).reshape(self.action_space.shape), -1.0, 1.0).astype(float)
        correction = np.zeros(5)
        correction[: len(a)] = a * self.scales[: len(a)]
        heading = None if self.edge else self.tracker.heading(self.pose, self.step_length)
        target = plan_in_sensor_frame(self.pose, correction, self.step_length, heading)
        self.steps += 1
        before = self.tracker.progress
        try:
            self.rig.sensor.check_tilt(target.roll, target.pitch)
        except TouchlabError as exc:
            self._finish_contact()
            reason = f"the sensor cannot be tilted so far at step {self.steps}: {exc}"
            return self._observation(), -self.weights["lost"], True, False, self._info(None, False, reason)
        try:
            contact = self.motion.contact(self.rig.robot, self.rig.sensor, target, self.steps)
        except SafetyLimitError as exc:
            self._finish_contact()
            reason = f"robot refused the move at step {self.steps}: {exc}"
            return self._observation(), -self.weights["lost"], True, False, self._info(None, False, reason)
        self._seen(contact.pose, contact.frames[contact.at])
        index, truth, off_route = self.tracker.update(self.pose)
        outcome = stop_reason(self.surface.route, self.surface.follow_kind, index, truth, off_route,
                              self.tracker.progress, self.settings, self.steps)
        completed, reason = outcome if outcome is not None else (False, "")
        if outcome is not None and not completed:
            reward = -self.weights["lost"]
        else:
            w = self.weights
            reward = (w["progress"] * (self.tracker.progress - before) / self.step_length
                      - w["depth"] * abs(truth.depth - self.setpoints[0]) / (w["depth_scale_mm"] * MM)
                      - w["tilt"] * math.degrees(truth.tilt) / w["tilt_scale_deg"]
                      - (w["offset"] * abs(truth.offset - self.setpoints[1]) / self.settings.max_offset if self.edge
                         else 0.0)
                      + (w["completed"] if completed else 0.0))
        return self._step_result(outcome, reward, truth, completed, reason, self.surface.route.length)

    def _seen(self, pose: Pose, frame: np.ndarray) -> None:
        self.pose = pose
        self.image = with_channels(frame)

    def _observation(self) -> Any:
        image = self.image.copy()
        if not self.observe_pose:
            return image
        rotation = rotation_matrix(self.pose)
        pose = np.concatenate([position(self.pose), rotation[:, 2], [math.cos(self.pose.yaw), math.sin(self.pose.yaw)]])
        return {"image": image, "pose": pose.astype(np.float32)}

    def _info(self, truth: ContactTruth | None, completed: bool, reason: str) -> dict[str, Any]:
        """The step's record; the truth keys are left out where there is none (a refused move), the edge's on a
        surface (no NaN: Gymnasium compares infos for determinism)."""
        info: dict[str, Any] = {"step": self.steps, "progress_mm": self.tracker.progress / MM,
                                "route_length_mm": self.surface.route.length / MM, "is_success": completed,
                                "reason": reason}
        if truth is None:
            return info
        info |= {"true_depth_mm": truth.depth / MM, "depth_error_mm": (truth.depth - self.setpoints[0]) / MM,
                 "tilt_error_deg": math.degrees(truth.tilt), "true_roll_deg": math.degrees(truth.roll),
                 "true_pitch_deg": math.degrees(truth.pitch)}
        if self.edge:
            info |= {"offset_mm": truth.offset / MM, "yaw_error_deg": math.degrees(truth.yaw - self.setpoints[2])}
        return info
