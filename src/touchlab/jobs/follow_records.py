"""What a follow run records beside its metrics, planar or 3-D: its tags, its per-step MLflow metrics, its video."""
from __future__ import annotations

import csv
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from omegaconf import DictConfig, OmegaConf

from touchlab.errors import TouchlabError
from touchlab.files import atomic_open

if TYPE_CHECKING:
    from touchlab.follow import FollowResult
    from touchlab.follow3d import Follow3DResult


def run_tags(cfg: DictConfig, result: FollowResult | Follow3DResult) -> dict[str, str]:
    """Outcome, failure reason and the experiment's ``row`` / ``paper`` blocks as ``row.*`` / ``paper.*`` tags."""
    tags = {
        "touchlab.outcome": "completed" if result.completed else "failed",
        **({} if result.completed else {"failure_reason": result.reason}),
        "touchlab.stop_reason": result.reason,
        "touchlab.object": str(cfg.object.name),
        "touchlab.motion": str(cfg.motion.name),
        "touchlab.perception": str(cfg.perception.name),
    }
    for block in ("row", "paper"):
        values = cfg.get(block)
        if values:
            for key, value in OmegaConf.to_container(values, resolve=True).items():
                tags[f"{block}.{key}"] = str(value)
    return tags


def log_step_metrics(rows: np.ndarray, columns: tuple[str, ...]) -> None:
    """Every per-step column (named by ``columns``, step first) as an MLflow metric indexed by step, in a few
    batched calls (not one per value)."""
    import time

    import mlflow
    from mlflow.entities import Metric
    from mlflow.tracking import MlflowClient

    run_id = mlflow.active_run().info.run_id
    now = int(time.time() * 1000)
    metrics = [Metric(name, float(row[k]), now, int(row[0]))
               for row in rows for k, name in enumerate(columns) if k > 0 and np.isfinite(row[k])]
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


def write_steps_csv(path: Path, rows: np.ndarray, columns: tuple[str, ...]) -> Path:
    """The per-step ``rows`` under their ``columns`` as a CSV (rounded to 4 decimals), written atomically."""
    with atomic_open(path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(columns)
        writer.writerows(np.round(rows, 4).tolist())
    return path


def outcome_text(result: FollowResult | Follow3DResult) -> str:
    """``completed``, or ``failed, `` and the first words of the stop reason (a plot title's outcome)."""
    return "completed" if result.completed else f"failed, {result.reason.split(':')[0]}"


def log_follow_outputs(cfg: DictConfig, result: FollowResult | Follow3DResult, metrics: dict[str, float],
                       rows: np.ndarray, columns: tuple[str, ...], csv_path: Path, out: Path, tracked: bool,
                       extra_tags: dict[str, str] | None = None) -> None:
    """Write the video (``cfg.video``) to ``out``; when ``tracked``, log the metrics, the tags (:func:`run_tags`
    and ``extra_tags``), the per-step metrics, the steps CSV and the video to the active run."""
    video = write_video(result.frames, out / "tactile.mp4", float(cfg.video_fps)) if cfg.video else None
    if not tracked:
        return
    import mlflow

    mlflow.log_metrics(metrics)
    mlflow.set_tags(run_tags(cfg, result) | (extra_tags or {}))
    log_step_metrics(rows, columns)
    mlflow.log_artifact(str(csv_path))
    if video is not None:
        mlflow.log_artifact(str(video))
