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
from touchlab.jobs.model_edit import existing_dataset, run_name, save_changed
from touchlab.model.store import load_model
from touchlab.schema import check_config
from touchlab.tracking import tracked_run


def run(cfg: DictConfig) -> Path:
    """Re-estimate ``model_path``'s statistics on the images of ``path``; the adapted model file."""
    check_config("adapt", cfg)
    if cfg.get("threads"):
        torch.set_num_threads(int(cfg.threads))
    source = str(cfg.model_path)
    images_path = existing_dataset(cfg.path, "the sensor's images (e.g. from `touchlab import` or `touchlab collect`)")
    images = unlabelled_images(images_path, cfg.get("taps"))
    model = load_model(source)
    with tracked_run(cfg, "adapt", run_name=run_name("adapt", source, images_path)) as mlrun:
        began = time.perf_counter()
        changes = model.adapt_statistics(images, batch_size=int(cfg.batch_size))
        seconds = time.perf_counter() - began
        metrics = {"images": float(len(images)), "layers": float(len(changes)), "seconds": seconds,
                   **{f"{key}_layer{k}": value for k, change in enumerate(changes) for key, value in change.items()}}
        path = save_changed(model, source, metrics, mlrun)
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
