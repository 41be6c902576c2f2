"""``touchlab adapt``: a trained network's batch-norm statistics re-estimated on another sensor's unlabelled
images (AdaBN, :mod:`touchlab.model.batch_stats`), written as a new model file and tracked in MLflow.

No label of ``path`` is read and no weight changes: only the feature means and variances each batch-norm
layer normalises by, so that a model trained on one sensor (the simulator) sees another's (a real TacTip's)
features distributed as in its training.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import torch
from omegaconf import DictConfig

from touchlab.dataset import open_dataset
from touchlab.errors import TouchlabError
from touchlab.model.store import load_model, save_like
from touchlab.schema import check_config
from touchlab.tracking import run_dir, tracked_run

FILE = "model.pt"


def run(cfg: DictConfig) -> Path:
    """Re-estimate ``model_path``'s statistics on the images of ``path``; the adapted model file."""
    check_config("adapt", cfg)
    if cfg.get("threads"):
        torch.set_num_threads(int(cfg.threads))
    source = str(cfg.model_path)
    images_path = Path(str(cfg.path)).expanduser()
    if not images_path.is_file():
        raise TouchlabError(f"path={cfg.path} does not exist; give a dataset of the sensor's images "
                            "(e.g. from `touchlab import` or `touchlab collect`)")
    images = unlabelled_images(images_path, cfg.get("taps"))
    model = load_model(source)
    out = run_dir()
    out.mkdir(parents=True, exist_ok=True)
    with tracked_run(cfg, "adapt", run_name=f"adapt-{Path(source).parent.name}-{images_path.stem}") as mlrun:
        began = time.perf_counter()
        changes = model.adapt_statistics(images, batch_size=int(cfg.batch_size))
        seconds = time.perf_counter() - began
        path = save_like(model, source, out / FILE)
        metrics = {"images": float(len(images)), "layers": float(len(changes)), "seconds": seconds,
                   **{f"{key}_layer{k}": value for k, change in enumerate(changes) for key, value in change.items()}}
        if mlrun is not None:
            import mlflow

            mlflow.set_tag("touchlab.source_model", source)
            mlflow.log_metrics(metrics)
            mlflow.log_artifact(str(path), artifact_path="model")
    print(f"[touchlab adapt] re-estimated {len(changes)} batch-norm layers of {source} on {len(images)} "
          f"unlabelled images of {images_path.name} (no label read, no weight changed); first layer to last, "
          "the features' means moved " + ", ".join(f"{c['mean_shift']:.2f}" for c in changes)
          + " old standard deviations and their spread changed ×" + ", ×".join(f"{c['std_ratio']:.2f}" for c in changes))
    print(f"[touchlab adapt] the adapted model: {path}")
    return path


def unlabelled_images(path: Path, taps: int | None = None) -> np.ndarray:
    """Every frame of the first ``taps`` taps (all if None) of the dataset at ``path``, ``[N, H, W(, C)]``."""
    with open_dataset(path) as data:
        images = data.load_images(data.first_taps(taps))
    return images.reshape(-1, *images.shape[2:])
