"""What a follow run records beside its metrics, planar or 3-D: its tags, its per-step MLflow metrics, its video."""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from omegaconf import DictConfig, OmegaConf

from touchlab.errors import TouchlabError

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
