"""``touchlab follow`` on a 3-D object: a pose servo following a surface or a 3-D edge (``+experiment=surface_dome``).

:mod:`touchlab.jobs.follow` hands its run here when the object is a
:class:`~touchlab.object.surface.SurfaceObject` or the policy a :class:`~touchlab.policy.pose.PosePolicy`
(both are needed). It builds the motion and the pose perception, runs :func:`touchlab.follow3d.follow3d`
and records what the planar follow does in 3-D: a per-step CSV and step-indexed MLflow metrics (the pose,
the true depth, tilt, offset and yaw errors, the perceived ones), the 3-D table's numbers (completion,
path length, mean absolute depth and tilt errors; on an edge the offset and yaw) and a 3-D trajectory plot.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from omegaconf import DictConfig

from touchlab.errors import TouchlabError
from touchlab.follow3d import Follow3DResult, Follow3DSettings, default_max_steps, follow3d
from touchlab.follow_plugins import build_motion, build_pose_perception
from touchlab.jobs.follow_records import log_follow_outputs, outcome_text, write_steps_csv
from touchlab.object.base import TactileObject
from touchlab.object.surface import SurfaceObject
from touchlab.policy.base import Policy
from touchlab.policy.pose import PosePolicy
from touchlab.pose import wrap_angle
from touchlab.pose3d import position, sensor_axis
from touchlab.rig import Rig
from touchlab.tracking import log_figure, tracked_run

MM = 1e-3
STEP_COLUMNS = ("step", "x_mm", "y_mm", "z_mm", "roll_deg", "pitch_deg", "yaw_deg", "true_depth_mm",
                "depth_error_mm", "tilt_error_deg", "true_offset_mm", "true_yaw_deg", "pred_depth_mm", "pred_Rx_deg",
                "pred_Ry_deg", "pred_offset_mm", "pred_yaw_deg", "off_route_mm", "progress_mm", "sense_ms",
                "think_ms")


def is_3d(obj: TactileObject, policy: Policy) -> bool:
    """Whether a follow is a 3-D one: the object is a SurfaceObject or the policy a PosePolicy (both must be)."""
    surface, pose = isinstance(obj, SurfaceObject), isinstance(policy, PosePolicy)
    if surface and not pose:
        raise TouchlabError(f"object={obj.name} is a 3-D object, which policy={policy.name} (a "
                            "planar contour servo) cannot follow; use policy=pose_servo (and motion=tap3d or slide3d, "
                            "perception=pose_oracle or a pose model's)")
    if pose and not surface:
        raise TouchlabError(f"policy={policy.name} follows 3-D objects; object={obj.name} is planar: "
                            "use policy=servo, or a 3-D object (object=dome, ...)")
    return surface


def run(cfg: DictConfig, rig: Rig, policy: PosePolicy, label: str, out: Path) -> dict[str, float]:
    """Follow ``rig.object``'s route with ``policy`` and record it; prints the outcome with the errors."""
    surface: SurfaceObject = rig.object
    if float(cfg.depth_offset_mm) != 0:
        raise TouchlabError(f"depth_offset_mm={cfg.depth_offset_mm} offsets a planar tap's depth; a pose servo holds "
                            "its own set-point: set policy.setpoint_depth_mm instead (and depth_offset_mm=0)")
    perception = build_pose_perception(cfg, surface)
    motion = build_motion(cfg)
    tilt = [math.radians(float(v)) for v in cfg.start_tilt_deg]
    settings = Follow3DSettings(
        start_offset=float(cfg.r_init_mm) * MM, start_tilt=(tilt[0], tilt[1]),
        max_offset=float(cfg.max_offset_mm) * MM, max_lift=float(cfg.max_lift_mm) * MM,
        max_steps=int(cfg.max_steps) if cfg.max_steps is not None else default_max_steps(surface.route,
                                                                                           policy.nominal_step),
        end_tolerance=float(cfg.end_tolerance_mm) * MM, keep_frames=bool(cfg.video), seed=int(cfg.seed))
    with tracked_run(cfg, "follow", run_name=label) as mlrun:
        result = follow3d(rig.robot, rig.sensor, surface, motion, perception, policy, settings)
        metrics = result.metrics(policy.setpoint_depth, policy.setpoint_offset, policy.setpoint_yaw)
        record(cfg, result, metrics, label, out, tracked=mlrun is not None)
    print(f"[touchlab follow] {label}: {'COMPLETED' if result.completed else 'FAILED'} after {int(metrics['steps'])} "
          f"steps, {metrics['distance_mm']:.0f} mm; {error_summary(metrics)} ({result.reason})")
    print(f"[touchlab follow] 3-D trajectory plot, steps.csv in {out}")
    return metrics


def error_summary(metrics: dict[str, float]) -> str:
    """The 3-D table's errors of one run in words: mean |depth error|, |tilt error| and on an edge |offset|, |yaw|."""
    text = f"mean |depth error| {metrics['mae_depth_mm']:.2f} mm, |tilt error| {metrics['mae_tilt_deg']:.2f}°"
    if "mae_offset_mm" in metrics:
        text += f", |offset| {metrics['mae_offset_mm']:.2f} mm, |yaw error| {metrics['mae_yaw_deg']:.2f}°"
    return text


def step_rows(result: Follow3DResult, setpoint_depth: float) -> np.ndarray:
    """One row per contact in ``STEP_COLUMNS`` order (mm, deg, ms); a component the perception does not read is NaN."""
    rows = []
    for rec in result.records:
        pose, truth, values = rec.pose, rec.truth, rec.estimate.values
        seen = [values.get(c, math.nan) for c in ("pose_z", "pose_Rx", "pose_Ry", "pose_x", "pose_Rz")]
        rows.append([rec.step, pose.x / MM, pose.y / MM, pose.z / MM, math.degrees(pose.roll), math.degrees(pose.pitch),
                     math.degrees(wrap_angle(pose.yaw)), truth.depth / MM, (truth.depth - setpoint_depth) / MM,
                     math.degrees(truth.tilt), truth.offset / MM, math.degrees(truth.yaw), seen[0] / MM,
                     math.degrees(seen[1]), math.degrees(seen[2]), seen[3] / MM, math.degrees(seen[4]),
                     rec.off_route / MM, rec.progress / MM, rec.sense_s * 1e3, rec.think_s * 1e3])
    return np.array(rows, dtype=float)


def record(cfg: DictConfig, result: Follow3DResult, metrics: dict[str, float], label: str, out: Path,
           tracked: bool) -> None:
    """Write steps.csv and the 3-D trajectory plot to ``out``; log them, the metrics and the tags to the active run."""
    import matplotlib.pyplot as plt

    from touchlab.plots3d import follow_trajectory_3d

    setpoint = metrics["setpoint_depth_mm"] * MM
    rows = step_rows(result, setpoint)
    csv_path = write_steps_csv(out / "steps.csv", rows, STEP_COLUMNS)
    errors = {"depth error (mm)": rows[:, 8], "tilt error (°)": rows[:, 9]}
    if result.follow_kind == "edge":
        errors |= {"offset (mm)": rows[:, 10], "yaw error (°)": rows[:, 11]}
    outcome = outcome_text(result)
    fig = follow_trajectory_3d(result.route.points, np.array([position(r.pose) for r in result.records]),
                               np.array([sensor_axis(r.pose) for r in result.records]), rows[:, 18] * MM, errors,
                               f"{label}: {outcome} ({int(metrics['steps'])} steps)\n{error_summary(metrics)}",
                               every=int(cfg.arrow_every))
    log_figure(fig, "trajectory.png", local_dir=out)
    plt.close(fig)
    log_follow_outputs(cfg, result, metrics, rows, STEP_COLUMNS, csv_path, out, tracked,
                       {"touchlab.follow": f"3d-{result.follow_kind}", "touchlab.policy": str(cfg.policy.name)})

