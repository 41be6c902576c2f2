"""``touchlab/EdgeFollow-v0``: contour following as a Gymnasium environment for learned policies.

The task of :mod:`touchlab.follow`, with the perception and the policy handed to an agent: every
step the sensor contacts the object (a tap, or a slide move) and the agent sees the tactile image
there; its action turns the sensor and moves it across the edge before the fixed tangential step
to the next contact. The rig, the motion plugin's contacts, the ground truth along
the contour (:class:`~touchlab.follow.ContourTracker`) and the stop rules
(:func:`~touchlab.follow.stop_reason`) are the follow loop's own, built from ``conf/env.yaml`` with
the same config groups as ``touchlab follow`` (Tactile Gym's edge-follow task is the model).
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
from touchlab.follow import ContourTracker, FollowSettings, default_max_steps, stop_reason
from touchlab.follow_plugins import build_motion
from touchlab.motion.base import Motion
from touchlab.perception.base import EdgeEstimate
from touchlab.policy.base import Action
from touchlab.policy.servo import plan
from touchlab.pose import Pose, wrap_angle
from touchlab.rig import build_rig
from touchlab.schema import check_config

MM = 1e-3
RESET_OPTIONS = ("r_init_mm",)


def env_config(overrides: Sequence[str] = ()) -> DictConfig:
    """``conf/env.yaml`` composed with Hydra-style ``overrides`` (``object=brick``, ``motion=slide``, ``step_mm=2``),
    checked as the ``touchlab`` command checks a job's (unknown keys and options, wrong types: one clear error)."""
    check_overrides("env", list(overrides))
    cfg = compose("env", list(overrides))
    with open_dict(cfg):
        del cfg["hydra"]
    return cfg


def plan_in_sensor_frame(pose: Pose, action: Action) -> Pose:
    """The next contact of an action in the sensor's own frame: turn by Δθ, then Δr along the new axis, Δe across it.

    This is Eq. 1's :func:`~touchlab.policy.servo.plan` with the edge estimate (r = 0, θ = −Δθ): the
    servo's action (Δr = −r, Δθ = −θ for the true r, θ) lands exactly where the follow loop's does.
    """
    return plan(pose, EdgeEstimate(0.0, -action.dtheta), action)


class EdgeFollowEnv(ContactFollowEnv):
    """Follow an object's edge by tapping or sliding, one contact per step.

    * Observation: the tactile image of the contact, uint8 ``[H, W, C]`` (C = the sensor's channels) (a tap's deepest frame, a
      slide move's last); with ``observe_pose`` a Dict of that ``image`` and the sensor ``pose``
      ``[x (m), y (m), cos yaw, sin yaw]`` in the object's frame.
    * Action: ``[-1, 1]²`` scaled to (Δr, Δθ) by ``max_dr_mm`` and ``max_dtheta_deg``; the sensor
      turns by Δθ, moves Δr along its new axis (+ = off the object) and ``step_mm`` across it.
    * Reward: ``reward.progress`` × arc length advanced / ``step_mm`` − ``reward.offset`` × |r| /
      ``max_offset_mm``, at the new contact; ``−reward.lost`` alone when the edge is lost (the robot
      refusing a move counts as lost), ``+reward.completed`` on the completing step.
    * Terminated on completing the contour or losing it; truncated after ``max_steps`` actions.

    ``info`` has the truth at every contact (``true_r_mm``, ``true_theta_deg``, ``progress_mm``,
    the pose), ``is_success`` and the stop ``reason`` (worded as ``touchlab follow``'s: its steps count
    contacts, the first one made by ``reset``).

    Gymnasium's ``SyncVectorEnv`` and ``AsyncVectorEnv`` both work. With a sensor that renders
    through MuJoCo's EGL (``sensor.height_source=depth_camera``) a forked worker hangs if its parent
    has rendered before forking; ``AsyncVectorEnv(..., context="spawn")`` works either way.
    """

    def __init__(self, overrides: Sequence[str] = (), motion: str | None = None, observe_pose: bool = False,
                 render_mode: str | None = None) -> None:
        """``overrides``: of ``conf/env.yaml`` (``object=brick``, ``sensor=tactip_flex``, ``reward.lost=5``);
        ``motion``: ``tap`` or ``slide`` unless ``overrides`` names one; ``observe_pose``: the Dict
        observation; ``render_mode``: None or ``rgb_array``."""
        self._check_render_mode(render_mode)
        overrides = list(overrides)
        if motion is not None and not any(o.split("=")[0].lstrip("+") == "motion" for o in overrides):
            overrides.insert(0, f"motion={motion}")
        self.cfg = env_config(overrides)
        check_config("env", self.cfg)
        self.observe_pose, self.render_mode = bool(observe_pose), render_mode
        self.rig = build_rig(self.cfg)
        self.contour = self.rig.object.contour
        self.step_length = float(self.cfg.step_mm) * MM
        self.max_dr = float(self.cfg.max_dr_mm) * MM
        self.max_dtheta = math.radians(float(self.cfg.max_dtheta_deg))
        self.settings = FollowSettings(
            r_init=float(self.cfg.r_init_mm) * MM, step=self.step_length, max_offset=float(self.cfg.max_offset_mm) * MM,
            max_steps=(int(self.cfg.max_steps) if self.cfg.max_steps is not None
                       else default_max_steps(self.contour, self.step_length)),
            end_tolerance=float(self.cfg.end_tolerance_mm) * MM)
        self.weights = {k: float(v) for k, v in self.cfg.reward.items()}
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        image = spaces.Box(0, 255, shape=(*self.rig.sensor.image_shape, self.rig.sensor.channels), dtype=np.uint8)
        self.observation_space = spaces.Dict({"image": image, "pose": self._pose_space()}) if self.observe_pose else image
        self.motion = self._build_motion()
        self.in_run = False
        self.tracker: ContourTracker | None = None
        self.pose: Pose | None = None
        self.image: np.ndarray | None = None
        self.steps = 0

    def _pose_space(self) -> spaces.Box:
        """Where a contact can be: within max_offset of the contour, plus the largest move of one action."""
        reach = self.settings.max_offset + math.hypot(self.max_dr, self.step_length)
        low = np.concatenate([self.contour.points.min(axis=0) - reach, [-1.0, -1.0]])
        high = np.concatenate([self.contour.points.max(axis=0) + reach, [1.0, 1.0]])
        return spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)

    def action_for(self, action: Action) -> np.ndarray:
        """The normalised env action of a policy's (Δr, Δθ) (its Δe is the env's ``step_mm``), clipped to [-1, 1]."""
        scaled = np.array([action.dr / self.max_dr, action.dtheta / self.max_dtheta], dtype=np.float32)
        return np.clip(scaled, -1.0, 1.0)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        """Lift out of any contact, draw the episode's start and sensor noise seed, make the first contact.

        ``options={"r_init_mm": r}`` starts this episode ``r`` mm off the edge instead of ``r_init_mm``.
        """
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = sorted(set(options) - set(RESET_OPTIONS))
        if unknown:
            raise TouchlabError(f"reset options {unknown}: not supported; the options are {', '.join(RESET_OPTIONS)}")
        self._finish_contact()
        rng = self.np_random
        r_init = float(options.get("r_init_mm", self.cfg.r_init_mm)) * MM
        r_init += float(rng.uniform(-1.0, 1.0)) * float(self.cfg.r_init_jitter_mm) * MM
        index = int(self.contour.index_at(float(rng.uniform(0.0, self.contour.length)))) if (
            self.cfg.random_start and self.contour.closed) else 0
        self.motion.begin(self.rig.robot, self.rig.sensor, int(rng.integers(2**31 - 1)))
        self.in_run = True
        self.tracker = ContourTracker(self.contour, self.step_length)
        self.steps = 0
        contact = self.motion.contact(self.rig.robot, self.rig.sensor, self.contour.edge_pose(index, r_init, 0.0), 0)
        self.pose, self.image = contact.pose, with_channels(contact.frames[contact.at])
        _, truth = self.tracker.update(self.pose)
        return self._observation(), self._info(truth, completed=False, reason="")

    def step(self, action: np.ndarray) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        if not self.in_run or self.tracker is None or self.pose is None:
            raise TouchlabError("EdgeFollowEnv.step before reset: call env.reset() first")
        a = np.clip(np.asarray(action, dtype=np.float32).reshape(2), -1.0, 1.0).astype(float)  # as the space holds it
        move = Action(dr=a[0] * self.max_dr, dtheta=a[1] * self.max_dtheta, de=self.step_length)
        self.steps += 1
        before = self.tracker.progress
        try:
            contact = self.motion.contact(self.rig.robot, self.rig.sensor, plan_in_sensor_frame(self.pose, move),
                                          self.steps)
        except SafetyLimitError as exc:
            self._finish_contact()
            truth = EdgeEstimate(math.nan, math.nan)
            reason = f"robot refused the move at step {self.steps}: {exc}"
            return self._observation(), -self.weights["lost"], True, False, self._info(truth, False, reason)
        self.pose, self.image = contact.pose, with_channels(contact.frames[contact.at])
        index, truth = self.tracker.update(self.pose)
        outcome = stop_reason(self.contour, index, truth, self.tracker.progress, self.settings, self.steps)
        completed, reason = outcome if outcome is not None else (False, "")
        if outcome is not None and not completed:
            reward = -self.weights["lost"]
        else:
            reward = (self.weights["progress"] * (self.tracker.progress - before) / self.step_length
                      - self.weights["offset"] * abs(truth.r) / self.settings.max_offset
                      + (self.weights["completed"] if completed else 0.0))
        return self._step_result(outcome, reward, truth, completed, reason, self.contour.length)

    def _build_motion(self) -> Motion:
        """The follow job's motion plugin, ``depth_offset_mm`` deeper, perceiving one image per contact (the
        observation: a motion's ``contact_frames``, where it has one, is 1)."""
        cfg = self.cfg.copy()
        if "contact_frames" in cfg.motion:
            cfg.motion.contact_frames = 1
        return build_motion(cfg)

    def _observation(self) -> Any:
        image = self.image.copy()
        if not self.observe_pose:
            return image
        pose = np.array([self.pose.x, self.pose.y, math.cos(self.pose.yaw), math.sin(self.pose.yaw)], dtype=np.float32)
        return {"image": image, "pose": pose}

    def _info(self, truth: EdgeEstimate, completed: bool, reason: str) -> dict[str, Any]:
        return {
            "step": self.steps,
            "true_r_mm": truth.r / MM,
            "true_theta_deg": math.degrees(truth.theta),
            "progress_mm": self.tracker.progress / MM,
            "contour_length_mm": self.contour.length / MM,
            "x_mm": self.pose.x / MM,
            "y_mm": self.pose.y / MM,
            "yaw_deg": math.degrees(wrap_angle(self.pose.yaw)),
            "is_success": completed,
            "reason": reason,
        }
