"""Surface and 3-D edge following: contact, perceive the pose, let the pose policy pick the next 6-DoF contact.

The 3-D counterpart of :mod:`touchlab.follow`, free of Hydra and MLflow like it: a
:class:`~touchlab.policy.pose.PosePolicy` servos on the perceived pose relative to a
:class:`~touchlab.object.surface.SurfaceObject`'s top (``follow_kind`` surface: along its route at a
depth, normal to it) or its 3-D edge (edge: on the edge, yawed to it), with a motion that reaches a
whole pose (``Motion.reaches_pose``). A :class:`RouteTracker` follows the progress along the
:class:`~touchlab.object.surface.Route3D` and every contact records the truth
(:mod:`touchlab.perception.pose_oracle`): the depth and tilt errors and, on an edge, the offset and yaw.
"""
from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from touchlab.convention import sim_tilt
from touchlab.errors import SafetyLimitError, TouchlabError
from touchlab.motion.base import Motion
from touchlab.object.surface import Route3D, SurfaceObject
from touchlab.perception.base import PoseEstimate, PosePerception
from touchlab.perception.pose_oracle import ContactTruth, edge_contact, edge_point, surface_contact
from touchlab.policy.base import Decision
from touchlab.policy.pose import PoseObservation, PosePastStep, PosePolicy
from touchlab.pose import Pose, wrap_angle
from touchlab.pose3d import frame_with_axis, normal_in_sensor, pose_from_matrix, position, rot_x, rot_y
from touchlab.robot.base import RobotBackend
from touchlab.sensor.base import SensorBackend
from touchlab.stop_rules import completed_reason, step_limit_reason

MM = 1e-3


@dataclass(frozen=True)
class Follow3DSettings:
    """Where to start and when to stop (m, rad): the start is the route's first point, ``start_offset``
    across an edge, ``start_depth`` below the surface (None: the policy's set-point) and tilted by
    ``start_tilt`` (roll, pitch relative to the surface); the run fails once the sensor is
    ``max_offset`` off the route (surface) or across the edge, or ``max_lift`` out of contact."""

    start_offset: float = 0.0
    start_depth: float | None = None
    start_tilt: tuple[float, float] = (0.0, 0.0)
    max_offset: float = 10 * MM
    max_lift: float = 5 * MM
    max_steps: int = 300
    end_tolerance: float = 3 * MM
    keep_frames: bool = False
    seed: int = 0


def default_max_steps(route: Route3D, step: float, factor: float = 2.5) -> int:
    """Step limit: ``factor`` times the steps one traversal of the route needs."""
    return max(1, math.ceil(route.length / step * factor))


@dataclass(frozen=True)
class StepRecord3D:
    """One contact: the sensor pose, the truth there (:class:`ContactTruth`), the perceived pose, the followed
    route point, the progress along the route (m), the distance from the route (m: the surface point's on a
    surface, the offset's size on an edge) and timings (s)."""

    step: int
    pose: Pose
    truth: ContactTruth
    estimate: PoseEstimate
    index: int
    progress: float
    off_route: float
    sense_s: float
    think_s: float


@dataclass
class Follow3DResult:
    """A 3-D trajectory and how it ended; ``metrics`` gives the 3-D table's numbers."""

    route: Route3D
    follow_kind: str
    records: list[StepRecord3D]
    completed: bool
    reason: str
    frames: list[np.ndarray] = field(default_factory=list)

    def metrics(self, setpoint_depth: float, setpoint_offset: float = 0.0, setpoint_yaw: float = 0.0) -> dict[str, float]:
        """Completion, steps, path length and the mean absolute true errors from the target pose (mm, deg);
        ``prediction_*`` compare the perception with the truth."""
        tips = np.array([position(rec.pose) for rec in self.records])
        depth = np.array([rec.truth.depth for rec in self.records])
        tilt = np.array([rec.truth.tilt for rec in self.records])
        seen_depth = np.array([rec.estimate.get("pose_z", math.nan) for rec in self.records])
        seen_tilt = np.array([_perceived_tilt_error(rec) for rec in self.records])
        step_s = np.array([rec.sense_s + rec.think_s for rec in self.records])
        metrics = {
            "completed": float(self.completed),
            "steps": float(len(self.records)),
            "distance_mm": float(np.linalg.norm(np.diff(tips, axis=0), axis=1).sum()) / MM if len(tips) > 1 else 0.0,
            "progress_mm": self.records[-1].progress / MM,
            "route_length_mm": self.route.length / MM,
            "setpoint_depth_mm": setpoint_depth / MM,
            "mae_depth_mm": float(np.abs(depth - setpoint_depth).mean()) / MM,
            "max_abs_depth_error_mm": float(np.abs(depth - setpoint_depth).max()) / MM,
            "mae_tilt_deg": math.degrees(float(tilt.mean())),
            "max_tilt_deg": math.degrees(float(tilt.max())),
            "mean_off_route_mm": float(np.mean([rec.off_route for rec in self.records])) / MM,
            "prediction_mae_depth_mm": float(np.nanmean(np.abs(seen_depth - depth))) / MM,
            "prediction_mae_tilt_deg": math.degrees(float(np.nanmean(seen_tilt))),
            "step_ms_median": float(np.median(step_s) * 1e3),
        }
        if self.follow_kind == "edge":
            offset = np.array([rec.truth.offset for rec in self.records])
            yaw = np.array([rec.truth.yaw for rec in self.records])
            seen_offset = np.array([rec.estimate.get("pose_x", math.nan) for rec in self.records])
            seen_yaw = np.array([rec.estimate.get("pose_Rz", math.nan) for rec in self.records])
            metrics |= {
                "setpoint_offset_mm": setpoint_offset / MM,
                "mae_offset_mm": float(np.abs(offset - setpoint_offset).mean()) / MM,
                "max_abs_offset_mm": float(np.abs(offset - setpoint_offset).max()) / MM,
                "mae_yaw_deg": math.degrees(float(np.abs(wrap_angle(yaw - setpoint_yaw)).mean())),
                "prediction_mae_offset_mm": float(np.nanmean(np.abs(seen_offset - offset))) / MM,
                "prediction_mae_yaw_deg": math.degrees(float(np.nanmean(np.abs(wrap_angle(seen_yaw - yaw))))),
            }
        return metrics


def _perceived_tilt_error(record: StepRecord3D) -> float:
    """The angle (rad) between the perceived and the true surface normal at one contact (NaN unread)."""
    values = record.estimate.values
    if "pose_Rx" not in values or "pose_Ry" not in values:
        return math.nan
    seen = normal_in_sensor(*sim_tilt(values["pose_Rx"], values["pose_Ry"]))
    true = normal_in_sensor(record.truth.roll, record.truth.pitch)
    return math.acos(float(np.clip(np.dot(seen, true), -1.0, 1.0)))


class RouteTracker:
    """The route point the sensor is following, found near the last one, and the progress along the route.

    As :class:`touchlab.follow.ContourTracker`: after the first contact the search is limited to an arc
    window of ``2·step + margin`` each way round the last point, so a shortcut across the route is not
    counted as followed. On an edge it gives the edge truth there (:func:`edge_contact`); on a surface the
    truth is the top's under the sensor (:func:`surface_contact`) and the route gives the progress and how
    far off it the sensor is.
    """

    def __init__(self, surface: SurfaceObject, step: float, margin: float = 5 * MM) -> None:
        self.surface, self.route, self.step, self.margin = surface, surface.route, step, margin
        self.index: int | None = None
        self.progress = 0.0

    def update(self, pose: Pose) -> tuple[int, ContactTruth, float]:
        """Track ``pose``: the followed point's index, the truth and the distance from the route (m)."""
        route = self.route
        if self.index is None:
            candidates = np.arange(len(route.points))
        else:
            along = self._along(self.index)
            candidates = np.flatnonzero(np.abs(along) <= 2 * self.step + self.margin)
        if self.surface.follow_kind == "edge":
            index, truth = edge_contact(route, pose, candidates)
            off = abs(truth.offset)
        else:
            truth = surface_contact(self.surface, pose)
            index, _, point, _, _ = edge_point(route, truth.point, candidates)
            off = float(np.linalg.norm(truth.point - point))
        if self.index is not None:
            self.progress += float(self._along(self.index)[index])
        self.index = index
        return index, truth, off

    def _along(self, index: int) -> np.ndarray:
        """Arc length of every route point from point ``index`` (wrapped to ±half a length on a closed route)."""
        along = self.route.arc_length - self.route.arc_length[index]
        if self.route.closed:
            along = (along + self.route.length / 2) % self.route.length - self.route.length / 2
        return along

    def heading(self, pose: Pose, lookahead: float) -> np.ndarray:
        """The unit direction from the sensor towards the route ``lookahead`` ahead of the followed point."""
        route, index = self.route, 0 if self.index is None else self.index
        along = self._along(index)
        ahead = np.flatnonzero(along >= lookahead - 1e-12)
        goal = route.points[ahead[np.argmin(along[ahead])]] if len(ahead) else route.points[-1]
        way = goal - position(pose)
        if np.linalg.norm(way) < 1e-9:
            return route.directions[index]
        return way / np.linalg.norm(way)


def start_pose_3d(surface: SurfaceObject, settings: Follow3DSettings, depth: float) -> Pose:
    """The route's first point: the sensor along its normal ``depth`` below it (``settings.start_depth`` if set),
    its x axis along the edge normal (edge) or, on a surface, which sets no yaw, along the work frame's x (the
    robots' neutral yaw: an arm turned 90° about the tool reaches less), ``start_offset`` across an edge and
    tilted by ``start_tilt`` relative to the surface."""
    route = surface.route
    normal = route.normals[0]
    edge = surface.follow_kind == "edge"
    x_axis = route.edge_normals[0] if edge else np.array([1.0, 0.0, 0.0])
    frame = frame_with_axis(normal, x_axis) @ rot_y(settings.start_tilt[1]) @ rot_x(settings.start_tilt[0])
    point = route.points[0] + (settings.start_offset * route.edge_normals[0] if edge else 0.0)
    depth = depth if settings.start_depth is None else settings.start_depth
    return pose_from_matrix(point - depth * frame[:, 2], frame, 0.0)


def stop_reason(route: Route3D, follow_kind: str, index: int, truth: ContactTruth, off_route: float,
                progress: float, settings: Follow3DSettings, step: int) -> tuple[bool, str] | None:
    """How a 3-D follow ends at the contact of ``step``: ``(completed, reason)``, or None to go on."""
    if off_route > settings.max_offset:
        what = "offset across the edge" if follow_kind == "edge" else "distance from the route"
        return False, (f"lost the {follow_kind} at step {step}: {what} {off_route / MM:.1f} mm exceeds "
                       f"max_offset_mm={settings.max_offset / MM:g} after {progress / MM:.0f} of "
                       f"{route.length / MM:.0f} mm")
    if truth.depth < -settings.max_lift:
        return False, (f"lost contact at step {step}: the pad is {-truth.depth / MM:.1f} mm off the surface "
                       f"(max_lift_mm={settings.max_lift / MM:g})")
    done = completed_reason(route.closed, route.length, route.arc_length[index], progress, settings.end_tolerance,
                            step, "route", "route")
    return None if done is None else (True, done)


def follow3d(robot: RobotBackend, sensor: SensorBackend, surface: SurfaceObject, motion: Motion,
             perception: PosePerception, policy: PosePolicy, settings: Follow3DSettings,
             on_step: Callable[[StepRecord3D], None] | None = None) -> Follow3DResult:
    """Follow ``surface``'s route (its top or its 3-D edge) from its start until it is traversed, lost
    (:func:`stop_reason`) or the step limit is hit."""
    if not motion.reaches_pose:
        raise TouchlabError(f"motion={motion.name} presses straight down from over a flat top; a pose servo on a "
                            "3-D object needs a motion that reaches a whole pose: motion=tap3d or motion=slide3d")
    policy.reset()
    route, kind = surface.route, surface.follow_kind
    target = start_pose_3d(surface, settings, policy.setpoint_depth)
    tracker = RouteTracker(surface, policy.nominal_step)
    records: list[StepRecord3D] = []
    history: list[PosePastStep] = []
    frames_kept: list[np.ndarray] = []
    completed, reason = False, ""
    motion.begin(robot, sensor, settings.seed)
    try:
        for step in range(settings.max_steps):
            began = time.perf_counter()
            try:
                contact = motion.contact(robot, sensor, target, step)
            except SafetyLimitError as exc:
                reason = f"robot refused the move at step {step}: {exc}"
                break
            sensed_at = time.perf_counter()
            estimate = perception(contact.frames, contact.pose)
            index, truth, off_route = tracker.update(contact.pose)
            heading = tracker.heading(contact.pose, policy.nominal_step) if kind == "surface" else None
            decision: Decision = policy.decide_pose(PoseObservation(estimate, contact.pose, kind, target, step,
                                                                    tuple(history), heading))
            think_s = time.perf_counter() - sensed_at
            history.append(PosePastStep(contact.pose, estimate, decision))
            target = decision.target
            record = StepRecord3D(step, contact.pose, truth, estimate, index, tracker.progress, off_route,
                                  sensed_at - began, think_s)
            records.append(record)
            if settings.keep_frames:
                frames_kept.append(contact.frames[contact.at])
            if on_step is not None:
                on_step(record)
            outcome = stop_reason(route, kind, index, truth, off_route, tracker.progress, settings, step)
            if outcome is not None:
                completed, reason = outcome
                break
        else:
            reason = step_limit_reason(settings.max_steps, tracker.progress, route.length)
    finally:
        motion.end(robot, sensor)
    if not records:
        raise TouchlabError(f"3-D follow made no contact: {reason}")
    return Follow3DResult(route, kind, records, completed, reason, frames_kept)
