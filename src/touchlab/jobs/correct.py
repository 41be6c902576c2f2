"""``touchlab correct``: a trained model's readings corrected for a new sensor from a few of its labelled taps
(:mod:`touchlab.model.reading_correction`), written as a new model file and tracked in MLflow.

The model reads the labelled taps; a polynomial from its readings to their labels is fitted by ridge least
squares, its degree the one of ``degrees`` with the lowest ``folds``-fold cross-validated error on those taps.
No weight of the network changes: the correction is kept beside them in the model file, and every
``predict`` (evaluate, follow, transfer) applies it. A Gaussian head's σ stays that of the uncorrected reading.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from omegaconf import DictConfig

from touchlab.dataset import open_dataset
from touchlab.errors import TouchlabError
from touchlab.model.base import EdgePoseModel
from touchlab.jobs.model_edit import existing_dataset, run_name, save_changed
from touchlab.model.reading_correction import cross_validated, fit_correction
from touchlab.model.store import load_model
from touchlab.schema import check_config
from touchlab.tracking import tracked_run


def run(cfg: DictConfig) -> Path:
    """Fit ``model_path``'s reading correction on the labelled taps of ``path``; the corrected model file."""
    check_config("correct", cfg)
    if cfg.get("threads"):
        torch.set_num_threads(int(cfg.threads))
    if not isinstance(cfg.model_path, str):
        raise TouchlabError(f"model_path={list(cfg.model_path)}: correct one model at a time (an ensemble's members "
                            "each with its own correction)")
    source = cfg.model_path
    labelled = existing_dataset(cfg.path, "the new sensor's labelled taps (e.g. from `touchlab import`)")
    model = load_model(source)
    if model.reading_correction is not None:
        raise TouchlabError(f"{source} already keeps a reading correction; correct the model it was made from")
    readings, truth, taps = labelled_readings(model, labelled, cfg.get("taps"))
    degrees = sorted({int(d) for d in cfg.degrees})
    held_out = cross_validated(readings, truth, degrees, int(cfg.folds), float(cfg.ridge), int(cfg.seed))
    if not held_out:
        raise TouchlabError(f"degrees={degrees}: {len(truth)} labelled readings are too few to cross-validate any of "
                            f"them in folds={cfg.folds}; label more taps or try degrees=[1]")
    degree = min(held_out, key=lambda d: (round(held_out[d], 12), d))
    correction = fit_correction(readings, truth, degree, float(cfg.ridge))
    before = np.abs(readings - truth).mean(axis=0)
    after = np.abs(correction(readings) - truth).mean(axis=0)
    names = model.task.keys
    with tracked_run(cfg, "correct", run_name=run_name("correct", source, labelled)) as mlrun:
        model.correct_readings(correction)
        metrics = {"taps": float(taps), "frames": float(len(truth)), "degree": float(degree),
                   **{f"cv_error_degree{d}": e for d, e in held_out.items()},
                   **{f"labelled_mae_{n}_before": float(b) for n, b in zip(names, before)},
                   **{f"labelled_mae_{n}_after": float(a) for n, a in zip(names, after)}}
        path = save_changed(model, source, metrics, mlrun)
    print(f"[touchlab correct] {source} read {len(truth)} frames of {taps} labelled taps of {labelled.name}; "
          "cross-validated error (mean MAE over targets in their spreads) by degree: "
          + ", ".join(f"{d}: {e:.3f}" for d, e in held_out.items()) + f"; kept degree {degree}")
    print("[touchlab correct] MAE on those taps before → after: "
          + ", ".join(f"{n} {b:.3g} → {a:.3g}" for n, b, a in zip(names, before, after))
          + " (fitted on them: score the model on other taps)")
    print(f"[touchlab correct] the corrected model: {path}")
    return path


def labelled_readings(model: EdgePoseModel, path: Path, taps: int | None = None) -> tuple[np.ndarray, np.ndarray, int]:
    """``model``'s readings of every frame of the first ``taps`` taps of ``path`` and the taps' labels (one row a
    frame), both ``[frames, targets]``, and the number of taps read."""
    with open_dataset(path) as data:
        chosen = data.first_taps(taps)
        truth = data.targets(model.task)[:len(chosen)]
        images = data.load_images(chosen)
    frames = images.shape[1]
    readings = np.concatenate([model.predict(images[i:i + 64].reshape(-1, *images.shape[2:]))
                               for i in range(0, len(images), 64)])
    return readings, np.repeat(truth, frames, axis=0), len(chosen)
