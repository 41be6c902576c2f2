"""Contour following (paper §III-D): contact, perceive the edge, let the policy pick the next contact.

This module is the loop alone, free of Hydra and MLflow, so tests and benchmarks drive it
directly; ``touchlab.jobs.follow`` builds its parts from a config and records the result.

One step: *contact* (the :class:`~touchlab.motion.base.Motion` plugin at the target pose: a tap,
a slide to it, ...), *perceive* (the :class:`~touchlab.perception.base.Perception` plugin: r, θ
and their uncertainty), *decide* (the :class:`~touchlab.policy.base.Policy` plugin: the next target
from an :class:`~touchlab.policy.base.Observation`) and stop on completion or failure. The loop
reads nothing specific to any of the three. Ground truth (the true offset and angle to the contour
at every contact) is recorded beside the prediction, for the Table 1 metrics.
"""
from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from touchlab.contour import Contour
from touchlab.errors import SafetyLimitError, TouchlabError
from touchlab.motion.base import Motion
from touchlab.perception.base import EdgeEstimate, Perception
from touchlab.perception.oracle import edge_truth
from touchlab.policy.base import Action, Observation, PastStep, Policy
from touchlab.pose import Pose, wrap_angle
from touchlab.robot.base import RobotBackend
from touchlab.sensor.base import SensorBackend
from touchlab.stop_rules import completed_reason, step_limit_reason

MM = 1e-3


@dataclass(frozen=True)
class FollowSettings:
    """Where to start and when to stop (metres); ``step`` sizes the tracking window (None: the policy's
    :attr:`~touchlab.policy.base.Policy.nominal_step`); ``seed`` is the run's sensor-noise seed;
    ``depth_setpoint``: the motion's contact depth before the run's offset (the paper's Δ), which a
    policy holding the depth aims at (None: the motion's depth at the start)."""

    r_init: float = 0.0
    step: float | None = None
    max_offset: float = 15 * MM
    max_steps: int = 300
    end_tolerance: float = 3 * MM
    keep_frames: bool = False
    seed: int = 0
    depth_setpoint: float | None = None


def default_max_steps(contour: Contour, step: float, factor: float = 2.5) -> int:
    """Step limit: ``factor`` times the steps one traversal of the contour needs."""
    return max(1, math.ceil(contour.length / step * factor))


@dataclass(frozen=True)
class StepRecord:
    """One contact: where the sensor was, the truth and prediction there, the policy's action in the edge
    frame (None if its decision gives none), timings (s), and the motion's contact depth below the top
    (m; None for a motion without one)."""

    step: int
    pose: Pose
    truth: EdgeEstimate
    estimate: EdgeEstimate
    action: Action | None
    progress: float
    sense_s: float
    think_s: float
    depth: float | None = None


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
            "setpoint_r_mm": setpoint_r / MM,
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
    done = completed_reason(contour.closed, contour.length, contour.arc_length[index], progress,
                            settings.end_tolerance, step, "contour", "open contour")
    return None if done is None else (True, done)


def follow(robot: RobotBackend, sensor: SensorBackend, contour: Contour, motion: Motion,
           perception: Perception, policy: Policy, settings: FollowSettings,
           on_step: Callable[[StepRecord], None] | None = None) -> FollowResult:
    """Follow ``contour`` from its start until it is traversed, the edge is lost (:func:`stop_reason`)
    or the step limit is hit."""
    policy.reset()
    target = start_pose(contour, settings.r_init)
    records: list[StepRecord] = []
    history: list[PastStep] = []
    frames_kept: list[np.ndarray] = []
    tracker = ContourTracker(contour, policy.nominal_step if settings.step is None else settings.step)
    completed, reason = False, ""
    motion.begin(robot, sensor, settings.seed)
    setpoint = motion.contact_depth if settings.depth_setpoint is None else settings.depth_setpoint
    try:
        for step in range(settings.max_steps):
            began = time.perf_counter()
            depth = motion.contact_depth
            try:
                contact = motion.contact(robot, sensor, target, step)
            except SafetyLimitError as exc:
                reason = f"robot refused the move at step {step}: {exc}"
                break
            sensed_at = time.perf_counter()
            estimate = perception(contact.frames, contact.pose)
            decision = policy.decide(Observation(estimate, contact.pose, target, step, tuple(history), depth,
                                                 setpoint))
            think_s = time.perf_counter() - sensed_at
            history.append(PastStep(contact.pose, estimate, decision))
            target = decision.target
            if decision.depth is not None:
                motion.set_contact_depth(decision.depth)

            index, truth = tracker.update(contact.pose)
            progress = tracker.progress
            record = StepRecord(step, contact.pose, truth, estimate, decision.action, progress, sensed_at - began,
                                think_s, depth)
            records.append(record)
            if settings.keep_frames:
                frames_kept.append(contact.frames[contact.at])
            if on_step is not None:
                on_step(record)

            outcome = stop_reason(contour, index, truth, progress, settings, step)
            if outcome is not None:
                completed, reason = outcome
                break
        else:
            reason = step_limit_reason(settings.max_steps, tracker.progress, contour.length)
    finally:
        motion.end(robot, sensor)
    if not records:
        raise TouchlabError(f"follow made no contact: {reason}")
    return FollowResult(contour, records, completed, reason, frames_kept)
