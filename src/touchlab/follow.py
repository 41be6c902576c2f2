"""Contour following (paper §III-D): sense the edge, servo on the predicted pose, step along it.

This module is the loop alone, free of Hydra and MLflow, so tests and benchmarks drive it
directly; ``touchlab.jobs.follow`` builds its parts from a config and records the result.

One step: *sense* (a tap at the current pose, or a slide to it with frames taken on the way),
*perceive* (predicted edge pose r, θ), *plan* (the policy's action applied in the predicted edge
frame, Eq. 1) and stop on completion or failure. Ground truth (the true offset and angle to the
contour at every contact) is recorded beside the prediction, for the Table 1 metrics.
"""
from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from touchlab.contour import Contour
from touchlab.errors import SafetyLimitError, TouchlabError
from touchlab.model.base import EdgePoseModel
from touchlab.motion import Slide, Tap, peak_frames
from touchlab.policy.base import Action, Observation, Policy
from touchlab.pose import Pose, wrap_angle
from touchlab.robot.base import RobotBackend
from touchlab.sensor.base import SensorBackend

MM = 1e-3


@dataclass(frozen=True)
class EdgeEstimate:
    """An edge pose relative to the sensor: r (m, + = sensor off the object), θ = yaw − normal angle (rad);
    an ensemble's perception adds its members' spread (standard deviation, m and rad; 0 = not known)."""

    r: float
    theta: float
    r_spread: float = 0.0
    theta_spread: float = 0.0


def edge_truth(contour: Contour, pose: Pose) -> tuple[int, EdgeEstimate]:
    """Nearest contour index and the true edge pose of a sensor at ``pose`` (what a perfect model predicts)."""
    idx, offset = contour.nearest(pose.xy)
    index = int(idx[0])
    return index, EdgeEstimate(float(offset[0]), wrap_angle(pose.yaw - contour.normal_angle(index)))


def plan(pose: Pose, estimate: EdgeEstimate, action: Action) -> Pose:
    """The next contact pose (Eq. 1): Δr along the predicted normal, Δe along the predicted tangent, yaw + Δθ.

    The predicted outward normal points at φ = yaw − θ; the tangent (direction of travel) is the
    normal turned +90° (counter-clockwise), as for every ``Contour``.
    """
    phi = pose.yaw - estimate.theta
    normal = np.array([math.cos(phi), math.sin(phi)])
    tangent = np.array([-normal[1], normal[0]])
    x, y = pose.xy + action.dr * normal + action.de * tangent
    return Pose(float(x), float(y), pose.z, pose.roll, pose.pitch, wrap_angle(pose.yaw + action.dtheta))


class Perception(Protocol):
    """Frames (and, for the oracle, the true pose) in, an edge estimate out."""

    def __call__(self, frames: np.ndarray, pose: Pose) -> EdgeEstimate: ...


class ModelPerception:
    """A trained model's prediction of r and θ, averaged over the frames of one contact.

    Any model whose task predicts ``r`` (mm) and ``theta`` (deg) serves (edge_2d, edge_3d, edge_5d);
    its other targets are ignored. An ensemble also reports its members' spread of the contact's
    r and θ (each member averaged over the frames first), the uncertainty a policy may weigh.
    """

    def __init__(self, model: EdgePoseModel) -> None:
        from touchlab.model.ensemble import combine_members

        task = model.task
        units = {t.name: t.unit for t in task.targets}
        if units.get("r") != "mm" or units.get("theta") != "deg":
            raise TouchlabError(f"following a contour needs a model that predicts r (mm) and theta (deg); this one "
                                f"predicts {task.describe()}; train one with task=edge_2d (or edge_3d, edge_5d)")
        self.model = model
        self._columns = [task.keys.index("r_mm"), task.keys.index("theta_deg")]
        self._mean = lambda pred: combine_members(pred[:, None, :], task)[0]

    def __call__(self, frames: np.ndarray, pose: Pose) -> EdgeEstimate:
        from touchlab.model.ensemble import EnsembleModel

        if not isinstance(self.model, EnsembleModel):
            r_mm, theta_deg = self._mean(np.asarray(self.model.predict(frames), dtype=float))[self._columns]
            return EdgeEstimate(r_mm * MM, math.radians(theta_deg))
        members = self.model.predict_members(frames)
        r_mm, theta_deg = self._mean(self.model.combine(members))[self._columns]
        per_member = np.array([self._mean(m) for m in members])[:, self._columns]
        theta_gap = np.angle(np.exp(1j * np.radians(per_member[:, 1] - theta_deg)))
        return EdgeEstimate(r_mm * MM, math.radians(theta_deg), float(per_member[:, 0].std() * MM),
                            float(np.sqrt(np.mean(theta_gap ** 2))))


class OraclePerception:
    """The true edge pose from the exact contour: checks geometry and metrics without a CNN."""

    def __init__(self, contour: Contour) -> None:
        self.contour = contour

    def __call__(self, frames: np.ndarray, pose: Pose) -> EdgeEstimate:
        return edge_truth(self.contour, pose)[1]


def with_depth_offset(motion: Tap | Slide, offset: float) -> Tap | Slide:
    """A copy of ``motion`` whose contact is ``offset`` metres deeper (+) or shallower (−) than configured.

    A tap starts that much lower (the paper's Δ: a tap may start below the surface); a slide drops
    that much further. The robot's depth limit still applies to the result.
    """
    deeper = copy.copy(motion)
    if isinstance(motion, Tap):
        deeper.start_above = motion.start_above - offset
        if deeper.depth - deeper.start_above <= 0:
            raise TouchlabError(f"depth_offset_mm={offset / MM:g} leaves the tap above the surface "
                                f"(start {deeper.start_above / MM:g} mm above, down {deeper.depth / MM:g} mm); "
                                "use a larger offset or a deeper tap (motion.depth_mm)")
    elif isinstance(motion, Slide):
        deeper.drop = motion.drop + offset
        if deeper.drop - deeper.start_above <= 0:
            raise TouchlabError(f"depth_offset_mm={offset / MM:g} leaves the slide above the surface "
                                f"(drop {deeper.drop / MM:g} mm from {deeper.start_above / MM:g} mm above); "
                                "use a larger offset or motion.drop_mm")
    else:
        raise TouchlabError(f"motion {type(motion).__name__} is neither a Tap nor a Slide")
    return deeper


class TapSensing:
    """Tap at each contact: sensor reset (no shear history), a tap, the ``keep`` frames around the peak.

    With ``early_stop`` the tap's frames end as soon as the window after the peak is complete
    (:meth:`Tap.run`'s ``stop_after_peak``): the same kept frames, without rendering the lift.
    """

    def __init__(self, tap: Tap, keep: int = 7, seed: int = 0, early_stop: bool = True) -> None:
        self.tap, self.keep, self.seed = tap, int(keep), int(seed)
        self.after_peak = self.keep - 1 - self.keep // 2 if early_stop else None

    def sense(self, robot: RobotBackend, sensor: SensorBackend, pose: Pose, step: int) -> tuple[np.ndarray, Pose]:
        """Frames of one tap at ``pose`` and the pose at the deepest (peak) frame."""
        sensor.reset(seed=self.seed * 1_000_003 + step)
        result = self.tap.run(robot, sensor, pose, stop_after_peak=self.after_peak)
        kept, peak = peak_frames(result.frames, self.keep, return_peak=True)
        return kept, result.poses[peak]

    def finish(self, robot: RobotBackend, sensor: SensorBackend) -> None:
        """Nothing to do: a tap ends above the surface."""


class SlideSensing:
    """Drop into contact once, then slide to each contact; perceive on the last ``use_frames`` frames of a move.

    The last frames are taken where the sensor now is (the pose whose r, θ the policy needs);
    earlier frames of the move lag behind it along the path. The sensor is reset only before the drop,
    so shear builds up across moves as it does when sliding.
    """

    def __init__(self, slide: Slide, use_frames: int = 2, seed: int = 0) -> None:
        if not 1 <= int(use_frames) <= slide.frames_per_move:
            raise TouchlabError(f"slide_frames_used={use_frames} must be in [1, motion.frames_per_move="
                                f"{slide.frames_per_move}]")
        self.slide, self.use_frames, self.seed = slide, int(use_frames), int(seed)
        self.in_contact = False

    def sense(self, robot: RobotBackend, sensor: SensorBackend, pose: Pose, step: int) -> tuple[np.ndarray, Pose]:
        """The first call lowers into contact at ``pose``; later calls slide there at constant depth."""
        if not self.in_contact:
            sensor.reset(seed=self.seed)
            frame = self.slide.start(robot, sensor, pose)
            self.in_contact = True
            return frame[None], robot.frame_pose(sensor)
        frames = self.slide.move(robot, sensor, pose)
        return frames[-self.use_frames:], robot.frame_pose(sensor)

    def finish(self, robot: RobotBackend, sensor: SensorBackend) -> None:
        """Lift out of contact."""
        if self.in_contact:
            self.slide.lift(robot, sensor)
            self.in_contact = False


class Sensing(Protocol):
    def sense(self, robot: RobotBackend, sensor: SensorBackend, pose: Pose, step: int) -> tuple[np.ndarray, Pose]: ...

    def finish(self, robot: RobotBackend, sensor: SensorBackend) -> None: ...


@dataclass(frozen=True)
class FollowSettings:
    """Where to start and when to stop (metres); ``step`` is the policy's tangential step."""

    r_init: float = 0.0
    step: float = 3 * MM
    max_offset: float = 15 * MM
    max_steps: int = 300
    end_tolerance: float = 3 * MM
    keep_frames: bool = False


def default_max_steps(contour: Contour, step: float, factor: float = 2.5) -> int:
    """Step limit: ``factor`` times the steps one traversal of the contour needs."""
    return max(1, math.ceil(contour.length / step * factor))


@dataclass(frozen=True)
class StepRecord:
    """One contact: where the sensor was, the truth and prediction there, the action taken, timings (s)."""

    step: int
    pose: Pose
    truth: EdgeEstimate
    estimate: EdgeEstimate
    action: Action
    progress: float
    sense_s: float
    think_s: float


@dataclass
class FollowResult:
    """A trajectory and how it ended; ``metrics`` gives the Table 1 numbers."""

    contour: Contour
    records: list[StepRecord]
    completed: bool
    reason: str
    frames: list[np.ndarray] = field(default_factory=list)

    def metrics(self, setpoint_r: float = 0.0) -> dict[str, float]:
        """Completion, steps, distance and mean absolute errors relative to the true contour (mm, deg).

        The errors are those of the sensor at each contact relative to the followed contour point
        (:class:`ContourTracker`): the paper's Table 1 numbers; ``prediction_*`` compare the
        perception with that truth.
        """
        xy = np.array([rec.pose.xy for rec in self.records])
        true = np.array([[rec.truth.r, rec.truth.theta] for rec in self.records])
        pred = np.array([[rec.estimate.r, rec.estimate.theta] for rec in self.records])
        step_s = np.array([rec.sense_s + rec.think_s for rec in self.records])
        distance = float(np.linalg.norm(np.diff(xy, axis=0), axis=1).sum()) if len(xy) > 1 else 0.0
        pred_err = np.abs(pred - true)
        pred_err[:, 1] = np.abs([wrap_angle(a) for a in pred[:, 1] - true[:, 1]])
        return {
            "completed": float(self.completed),
            "steps": float(len(self.records)),
            "distance_mm": distance / MM,
            "progress_mm": self.records[-1].progress / MM,
            "contour_length_mm": self.contour.length / MM,
            "mae_r_mm": float(np.abs(true[:, 0]).mean() / MM),
            "mae_theta_deg": float(np.degrees(np.abs(true[:, 1]).mean())),
            "mae_r_from_setpoint_mm": float(np.abs(true[:, 0] - setpoint_r).mean() / MM),
            "max_abs_r_mm": float(np.abs(true[:, 0]).max() / MM),
            "prediction_mae_r_mm": float(pred_err[:, 0].mean() / MM),
            "prediction_mae_theta_deg": float(np.degrees(pred_err[:, 1].mean())),
            "step_ms_median": float(np.median(step_s) * 1e3),
        }


class ContourTracker:
    """The contour point the sensor is following, found near the last one, and the progress along it.

    The nearest point of the whole contour can jump across a narrow feature (the tip of the banana,
    a neighbouring turn of the spiral) when the sensor cuts across it, which would count a skipped
    stretch as followed. So after the first contact the search is limited to an arc window of
    ``2·step + margin`` each way around the last point: room for a step and the jump of the nearest
    point across a corner at a few mm offset, but not for a shortcut, which then shows as a growing
    offset until the edge counts as lost. The offset is the signed distance to the followed point
    (+ off the object), θ the yaw relative to its normal.
    """

    def __init__(self, contour: Contour, step: float, margin: float = 5 * MM) -> None:
        self.contour, self.step, self.margin = contour, step, margin
        self.index: int | None = None
        self.progress = 0.0

    def update(self, pose: Pose) -> tuple[int, EdgeEstimate]:
        """Track ``pose``: the followed point's index and the true edge pose there; advances ``progress``."""
        contour, arc = self.contour, self.contour.arc_length
        if self.index is None:
            index, truth = edge_truth(contour, pose)
        else:
            along = arc - arc[self.index]
            if contour.closed:
                along = (along + contour.length / 2) % contour.length - contour.length / 2
            window = 2 * self.step + self.margin
            index, distance = self._nearest_segment(pose.xy, np.flatnonzero(np.abs(along) <= window))
            side = 1.0 if (pose.xy - contour.points[index]) @ contour.normals[index] >= 0 else -1.0
            truth = EdgeEstimate(side * distance, wrap_angle(pose.yaw - contour.normal_angle(index)))
            self.progress += float(along[index])
        self.index = index
        return index, truth

    def _nearest_segment(self, xy: np.ndarray, candidates: np.ndarray) -> tuple[int, float]:
        """Among the polyline segments starting at ``candidates``: the nearer end's index and the exact distance."""
        points = self.contour.points
        ends = (candidates + 1) % len(points)
        if not self.contour.closed:
            keep = candidates < len(points) - 1
            candidates, ends = candidates[keep], ends[keep]
        start, seg = points[candidates], points[ends] - points[candidates]
        t = np.clip(np.einsum("ij,ij->i", xy - start, seg) / np.einsum("ij,ij->i", seg, seg), 0.0, 1.0)
        gaps = xy - (start + t[:, None] * seg)
        best = int(np.argmin(np.einsum("ij,ij->i", gaps, gaps)))
        index = int(candidates[best] if t[best] < 0.5 else ends[best])
        return index, float(np.linalg.norm(gaps[best]))


def start_pose(contour: Contour, r_init: float) -> Pose:
    """The contour's start point (index 0), ``r_init`` off the edge along its normal, yaw along the normal."""
    return contour.edge_pose(0, r_init, 0.0)


def stop_reason(contour: Contour, index: int, truth: EdgeEstimate, progress: float, settings: FollowSettings,
                step: int) -> tuple[bool, str] | None:
    """How a follow ends at the contact of ``step``: ``(completed, reason)``, or None to go on.

    Closed contours complete when the progress (arc length of the followed point, unwrapped; see
    :class:`ContourTracker`) reaches one full length; open ones when the followed point (``index``)
    is within ``end_tolerance`` of the end. The edge counts as lost when the true offset exceeds
    ``max_offset``.
    """
    if abs(truth.r) > settings.max_offset:
        return False, (f"lost the edge at step {step}: true offset {truth.r / MM:+.1f} mm from the contour "
                       f"exceeds max_offset_mm={settings.max_offset / MM:g} "
                       f"after {progress / MM:.0f} of {contour.length / MM:.0f} mm")
    if contour.closed and progress >= contour.length:
        return True, f"completed: closed contour traversed once in {step + 1} steps"
    if not contour.closed and contour.arc_length[index] >= contour.length - settings.end_tolerance and progress > 0:
        return True, f"completed: reached the end of the open contour in {step + 1} steps"
    return None


def follow(robot: RobotBackend, sensor: SensorBackend, contour: Contour, sensing: Sensing,
           perception: Perception, policy: Policy, settings: FollowSettings,
           on_step: Callable[[StepRecord], None] | None = None) -> FollowResult:
    """Follow ``contour`` from its start until it is traversed, the edge is lost (:func:`stop_reason`)
    or the step limit is hit."""
    policy.reset()
    pose = start_pose(contour, settings.r_init)
    records: list[StepRecord] = []
    frames_kept: list[np.ndarray] = []
    tracker = ContourTracker(contour, settings.step)
    completed, reason = False, ""
    try:
        for step in range(settings.max_steps):
            began = time.perf_counter()
            try:
                frames, sensed = sensing.sense(robot, sensor, pose, step)
            except SafetyLimitError as exc:
                reason = f"robot refused the move at step {step}: {exc}"
                break
            sensed_at = time.perf_counter()
            estimate = perception(frames, sensed)
            action = policy.decide(Observation(estimate.r, estimate.theta, estimate.r_spread, estimate.theta_spread))
            # the step is taken from where the sensor was; the tilt is the commanded one (no drift)
            pose = plan(sensed, estimate, action).moved(roll=pose.roll, pitch=pose.pitch)
            think_s = time.perf_counter() - sensed_at

            index, truth = tracker.update(sensed)
            progress = tracker.progress
            record = StepRecord(step, sensed, truth, estimate, action, progress, sensed_at - began, think_s)
            records.append(record)
            if settings.keep_frames:
                frames_kept.append(frames[len(frames) // 2] if len(frames) > 1 else frames[0])
            if on_step is not None:
                on_step(record)

            outcome = stop_reason(contour, index, truth, progress, settings, step)
            if outcome is not None:
                completed, reason = outcome
                break
        else:
            reason = (f"step limit: max_steps={settings.max_steps} reached after {tracker.progress / MM:.0f} "
                      f"of {contour.length / MM:.0f} mm")
    finally:
        sensing.finish(robot, sensor)
    if not records:
        raise TouchlabError(f"follow made no contact: {reason}")
    return FollowResult(contour, records, completed, reason, frames_kept)
