"""``touchlab follow``: a model (or the ground-truth oracle) servoing around an object's contour.

Builds the rig, motion, policy and perception from the config, runs :func:`touchlab.follow.follow`
and records the trajectory: a per-step CSV and step-indexed MLflow metrics (true pose, true and
predicted r/θ, action), the Table 1 numbers per run (completion, steps, distance, mean absolute
radial and angle error relative to the true contour), a Figs 7–11 style plot and optionally an MP4
of the tactile images. Experiment configs (``+experiment=table1_tap_rinit_m6``) add a ``row`` and
the ``paper``'s numbers, stored as tags so a report can put ours beside them.
"""
from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
from omegaconf import DictConfig, OmegaConf

from touchlab.errors import TouchlabError
from touchlab.files import atomic_open
from touchlab.follow import (
    FollowResult,
    FollowSettings,
    ModelPerception,
    OraclePerception,
    Perception,
    SlideSensing,
    TapSensing,
    default_max_steps,
    follow,
    with_depth_offset,
    wrap_angle,
)
from touchlab.motion import Slide, Tap
from touchlab.plugins import build, build_kind
from touchlab.rig import build_rig
from touchlab.schema import check_config
from touchlab.tracking import log_figure, run_dir, run_name_for, tracked_run

MM = 1e-3
STEP_COLUMNS = ("step", "x_mm", "y_mm", "z_mm", "yaw_deg", "true_r_mm", "true_theta_deg", "pred_r_mm",
                "pred_theta_deg", "dr_mm", "dtheta_deg", "de_mm", "progress_mm", "sense_ms", "think_ms")


def model_location(cfg: DictConfig) -> str | list[str]:
    """``model_path`` if set, else ``model_path_<motion.name>`` (``model_path_tap``: cnn_a, ``model_path_slide``: cnn_b);
    a list of paths is an ensemble."""
    key = f"model_path_{cfg.motion.name}"
    for value in (cfg.get("model_path"), cfg.get(key)):
        if value:
            return [str(v) for v in value] if OmegaConf.is_list(value) else str(value)
    raise TouchlabError(f"perception=model needs a trained model: pass model_path=PATH (or {key}=PATH; "
                        "the model.pt `touchlab train` printed, or runs:/RUN_ID/model/model.pt), "
                        "or use perception=oracle")


def build_perception(cfg: DictConfig, contour) -> Perception:  # noqa: ANN001 - a Contour
    if cfg.perception == "oracle":
        return OraclePerception(contour)
    from touchlab.model.store import load_model

    if cfg.get("threads"):
        import torch

        torch.set_num_threads(int(cfg.threads))
    from touchlab.device import place_model

    return ModelPerception(place_model(load_model(model_location(cfg)), cfg.get("device"), cfg.get("precision", 32)))


def build_sensing(cfg: DictConfig) -> TapSensing | SlideSensing:
    motion = build(cfg.motion, object, kind="motion")
    motion = with_depth_offset(motion, float(cfg.depth_offset_mm) * MM)
    if isinstance(motion, Tap):
        return TapSensing(motion, keep=int(cfg.frames_kept), seed=int(cfg.seed),
                          early_stop=bool(cfg.tap_early_stop))
    if isinstance(motion, Slide):
        return SlideSensing(motion, use_frames=int(cfg.slide_frames_used), seed=int(cfg.seed))
    raise TouchlabError(f"motion={cfg.motion.name} builds a {type(motion).__name__}; follow needs a Tap or a Slide")


def run_label(cfg: DictConfig) -> str:
    """``label``, else ``follow-<object>-<motion>-<perception>`` and the command line's other overrides."""
    return run_name_for(cfg, f"follow-{cfg.object.name}-{cfg.motion.name}-{cfg.perception}")


def run(cfg: DictConfig) -> dict[str, float]:
    check_config("follow", cfg)
    label = run_label(cfg)
    out = run_dir()
    out.mkdir(parents=True, exist_ok=True)
    with build_rig(cfg) as rig:
        contour = rig.object.contour
        perception = build_perception(cfg, contour)
        sensing = build_sensing(cfg)
        policy = build_kind("policy", cfg.policy)
        step = float(cfg.policy.step_mm) * MM
        settings = FollowSettings(
            r_init=float(cfg.r_init_mm) * MM,
            step=step,
            max_offset=float(cfg.max_offset_mm) * MM,
            max_steps=int(cfg.max_steps) if cfg.max_steps is not None else default_max_steps(contour, step),
            end_tolerance=float(cfg.end_tolerance_mm) * MM,
            keep_frames=bool(cfg.video),
        )
        with tracked_run(cfg, "follow", run_name=label) as mlrun:
            result = follow(rig.robot, rig.sensor, contour, sensing, perception, policy, settings)
            metrics = result.metrics(setpoint_r=float(cfg.policy.setpoint_r_mm) * MM)
            record(cfg, result, metrics, label, out, tracked=mlrun is not None)
    outcome = "COMPLETED" if result.completed else "FAILED"
    print(f"[touchlab follow] {label}: {outcome} after {int(metrics['steps'])} steps, "
          f"{metrics['distance_mm']:.0f} mm; MAE r {metrics['mae_r_mm']:.2f} mm, θ {metrics['mae_theta_deg']:.1f}° "
          f"({result.reason})")
    print(f"[touchlab follow] trajectory plot, steps.csv in {out}")
    return metrics


def record(cfg: DictConfig, result: FollowResult, metrics: dict[str, float], label: str, out: Path,
           tracked: bool) -> None:
    """Write steps.csv, the trajectory plot and the video to ``out``; log all of it to the active run."""
    from touchlab.plots import follow_trajectory

    rows = step_rows(result)
    csv_path = out / "steps.csv"
    with atomic_open(csv_path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(STEP_COLUMNS)
        writer.writerows(np.round(rows, 4).tolist())
    outcome = "completed" if result.completed else f"failed, {result.reason.split(':')[0]}"
    title = (f"{label}: {outcome} ({int(metrics['steps'])} steps)\n"
             f"MAE r {metrics['mae_r_mm']:.2f} mm, θ {metrics['mae_theta_deg']:.1f}°")
    xy = np.array([rec.pose.xy for rec in result.records])
    yaw = np.array([rec.pose.yaw for rec in result.records])
    fig = follow_trajectory(result.contour.points, result.contour.closed, xy, yaw, title, every=int(cfg.arrow_every))
    log_figure(fig, "trajectory.png", local_dir=out)
    import matplotlib.pyplot as plt

    plt.close(fig)
    video = write_video(result.frames, out / "tactile.mp4", float(cfg.video_fps)) if cfg.video else None
    if not tracked:
        return
    import mlflow

    mlflow.log_metrics(metrics)
    mlflow.set_tags(run_tags(cfg, result))
    log_step_metrics(rows)
    mlflow.log_artifact(str(csv_path))
    if video is not None:
        mlflow.log_artifact(str(video))


def step_rows(result: FollowResult) -> np.ndarray:
    """One row per contact in ``STEP_COLUMNS`` order (mm, deg, ms)."""
    rows = []
    for rec in result.records:
        rows.append([rec.step, rec.pose.x / MM, rec.pose.y / MM, rec.pose.z / MM,
                     math.degrees(wrap_angle(rec.pose.yaw)),
                     rec.truth.r / MM, math.degrees(rec.truth.theta), rec.estimate.r / MM,
                     math.degrees(rec.estimate.theta), rec.action.dr / MM, math.degrees(rec.action.dtheta),
                     rec.action.de / MM, rec.progress / MM, rec.sense_s * 1e3, rec.think_s * 1e3])
    return np.array(rows, dtype=float)


def run_tags(cfg: DictConfig, result: FollowResult) -> dict[str, str]:
    """Outcome, failure reason and the experiment's ``row`` / ``paper`` blocks as ``row.*`` / ``paper.*`` tags."""
    tags = {
        "touchlab.outcome": "completed" if result.completed else "failed",
        "failure_reason": "" if result.completed else result.reason,
        "touchlab.stop_reason": result.reason,
        "touchlab.object": str(cfg.object.name),
        "touchlab.motion": str(cfg.motion.name),
        "touchlab.perception": str(cfg.perception),
    }
    for block in ("row", "paper"):
        values = cfg.get(block)
        if values:
            for key, value in OmegaConf.to_container(values, resolve=True).items():
                tags[f"{block}.{key}"] = str(value)
    return tags


def log_step_metrics(rows: np.ndarray) -> None:
    """Every per-step column as an MLflow metric indexed by step, in a few batched calls (not one per value)."""
    import time

    import mlflow
    from mlflow.entities import Metric
    from mlflow.tracking import MlflowClient

    run_id = mlflow.active_run().info.run_id
    now = int(time.time() * 1000)
    metrics = [Metric(name, float(row[k]), now, int(row[0]))
               for row in rows for k, name in enumerate(STEP_COLUMNS) if k > 0 and np.isfinite(row[k])]
    client = MlflowClient()
    for start in range(0, len(metrics), 1000):
        client.log_batch(run_id, metrics=metrics[start:start + 1000])


def write_video(frames: list[np.ndarray], path: Path, fps: float) -> Path | None:
    """The tactile image at each contact as an MP4 (``mp4v``); None if there are no frames."""
    if not frames:
        return None
    import cv2

    height, width = frames[0].shape[:2]
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, (width, height))
    if not writer.isOpened():
        raise TouchlabError(f"could not open an MP4 writer for {path}; set video=false or install an OpenCV "
                            "build with FFmpeg")
    try:
        for frame in frames:
            writer.write(cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR if frame.ndim == 2 else cv2.COLOR_RGB2BGR))
    finally:
        writer.release()
    return path
