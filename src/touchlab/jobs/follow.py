"""``touchlab follow``: a model (or the ground-truth oracle) servoing around an object's contour.

Builds the rig and the motion, perception and policy plugins from the config (reading none of
their own keys), runs :func:`touchlab.follow.follow`
and records the trajectory: a per-step CSV and step-indexed MLflow metrics (true pose, true and
predicted r/θ, action), the Table 1 numbers per run (completion, steps, distance, mean absolute
radial and angle error relative to the true contour), a Figs 7–11 style plot and optionally an MP4
of the tactile images. Experiment configs (``+experiment=table1_tap_rinit_m6``) add a ``row`` and
the ``paper``'s numbers, stored as tags so a report can put ours beside them.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from omegaconf import DictConfig

from touchlab.contour import Contour
from touchlab.follow import FollowResult, FollowSettings, default_max_steps, follow
from touchlab.follow_plugins import build_motion, build_perception
from touchlab.jobs import follow3d
from touchlab.jobs.follow_records import log_follow_outputs, outcome_text, write_steps_csv
from touchlab.plugins import build_kind
from touchlab.policy.base import Action, Policy
from touchlab.pose import wrap_angle
from touchlab.rig import build_rig
from touchlab.schema import check_config
from touchlab.tracking import log_figure, run_dir, run_name_for, tracked_run

MM = 1e-3
STEP_COLUMNS = ("step", "x_mm", "y_mm", "z_mm", "yaw_deg", "true_r_mm", "true_theta_deg", "pred_r_mm",
                "pred_theta_deg", "dr_mm", "dtheta_deg", "de_mm", "progress_mm", "sense_ms", "think_ms",
                "depth_mm", "pred_z_mm")


def run_label(cfg: DictConfig) -> str:
    """``label``, else ``follow-<object>-<motion>-<perception>`` and the command line's other overrides."""
    return run_name_for(cfg, f"follow-{cfg.object.name}-{cfg.motion.name}-{cfg.perception.name}")


def run(cfg: DictConfig) -> dict[str, float]:
    """Follow the object's contour (or, for a 3-D object and a pose policy, its route: :mod:`touchlab.jobs.follow3d`)."""
    check_config("follow", cfg)
    label = run_label(cfg)
    out = run_dir()
    out.mkdir(parents=True, exist_ok=True)
    with build_rig(cfg) as rig:
        policy = build_kind("policy", cfg.policy)
        if follow3d.is_3d(rig.object, policy):
            return follow3d.run(cfg, rig, policy, label, out)
        contour = rig.object.contour
        perception = build_perception(cfg, contour)
        motion = build_motion(cfg)
        step = policy.nominal_step
        offset = float(cfg.depth_offset_mm) * MM  # the motion's depth before it is the one it was trained at
        settings = FollowSettings(
            depth_setpoint=None if motion.contact_depth is None else motion.contact_depth - offset,
            r_init=float(cfg.r_init_mm) * MM,
            step=step,
            max_offset=float(cfg.max_offset_mm) * MM,
            max_steps=step_limit(cfg, contour, policy),
            end_tolerance=float(cfg.end_tolerance_mm) * MM,
            keep_frames=bool(cfg.video),
            seed=int(cfg.seed),
        )
        with tracked_run(cfg, "follow", run_name=label) as mlrun:
            result = follow(rig.robot, rig.sensor, contour, motion, perception, policy, settings)
            metrics = result.metrics(setpoint_r=policy.setpoint_r)
            record(cfg, result, metrics, label, out, tracked=mlrun is not None)
    outcome = "COMPLETED" if result.completed else "FAILED"
    print(f"[touchlab follow] {label}: {outcome} after {int(metrics['steps'])} steps, "
          f"{metrics['distance_mm']:.0f} mm; MAE r {metrics['mae_r_mm']:.2f} mm, θ {metrics['mae_theta_deg']:.1f}° "
          f"({result.reason})")
    print(f"[touchlab follow] trajectory plot, steps.csv in {out}")
    return metrics


def step_limit(cfg: DictConfig, contour: Contour, policy: Policy) -> int:
    """``max_steps``, else 2.5 traversals' steps times the policy's most contacts per step (its re-taps)."""
    if cfg.max_steps is not None:
        return int(cfg.max_steps)
    return default_max_steps(contour, policy.nominal_step) * policy.contacts_per_step


def record(cfg: DictConfig, result: FollowResult, metrics: dict[str, float], label: str, out: Path,
           tracked: bool) -> None:
    """Write steps.csv, the trajectory plot and the video to ``out``; log all of it to the active run."""
    from touchlab.plots import follow_trajectory

    rows = step_rows(result)
    csv_path = write_steps_csv(out / "steps.csv", rows, STEP_COLUMNS)
    outcome = outcome_text(result)
    title = (f"{label}: {outcome} ({int(metrics['steps'])} steps)\n"
             f"MAE r {metrics['mae_r_mm']:.2f} mm, θ {metrics['mae_theta_deg']:.1f}°")
    xy = np.array([rec.pose.xy for rec in result.records])
    yaw = np.array([rec.pose.yaw for rec in result.records])
    fig = follow_trajectory(result.contour.points, result.contour.closed, xy, yaw, title, every=int(cfg.arrow_every))
    log_figure(fig, "trajectory.png", local_dir=out)
    import matplotlib.pyplot as plt

    plt.close(fig)
    log_follow_outputs(cfg, result, metrics, rows, STEP_COLUMNS, csv_path, out, tracked)


def step_rows(result: FollowResult) -> np.ndarray:
    """One row per contact in ``STEP_COLUMNS`` order (mm, deg, ms); the action columns are NaN for a policy
    that gives no edge-frame action, ``depth_mm`` (the motion's contact depth) for a motion without one and
    ``pred_z_mm`` (the perceived depth) for a perception that does not read it."""
    rows = []
    for rec in result.records:
        action = rec.action or Action(math.nan, math.nan, math.nan)
        rows.append([rec.step, rec.pose.x / MM, rec.pose.y / MM, rec.pose.z / MM,
                     math.degrees(wrap_angle(rec.pose.yaw)),
                     rec.truth.r / MM, math.degrees(rec.truth.theta), rec.estimate.r / MM,
                     math.degrees(rec.estimate.theta), action.dr / MM, math.degrees(action.dtheta),
                     action.de / MM, rec.progress / MM, rec.sense_s * 1e3, rec.think_s * 1e3,
                     math.nan if rec.depth is None else rec.depth / MM, rec.estimate.z / MM])
    return np.array(rows, dtype=float)
