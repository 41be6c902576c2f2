"""``touchlab translate``: train a real-to-sim image translator on paired datasets, tracked in MLflow.

Tap i of ``sim`` was rendered at the labelled pose of tap i of ``real`` (checked: the same taps, and the
label columns the two share agree). One frame of each of the first ``max_taps`` taps is paired, a seeded
``val_fraction`` of them held out. The job logs the per-epoch L1, the image distance between real and sim
before translation and between translated and sim after it on the held-out pairs (grey levels and pin
IoU), a side-by-side figure, and writes ``translator.pt`` (:mod:`touchlab.translation.store`).
"""
from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytorch_lightning as pl
import torch
from omegaconf import DictConfig, OmegaConf

from touchlab.plots import translation_examples
from touchlab.schema import check_config
from touchlab.tracking import log_figure, run_dir, tracked_run
from touchlab.training import split_taps
from touchlab.translation.base import ImageTranslator
from touchlab.translation.distance import grey_distance, pin_iou
from touchlab.translation.paired import PairedImages, Pairs, read_pairs
from touchlab.translation.store import build_translator, save_translator, translator_option
from touchlab.translation.training import History, fit_translator

FILE = "translator.pt"


def run(cfg: DictConfig) -> Path:
    check_config("translate", cfg)
    if cfg.get("threads"):
        torch.set_num_threads(int(cfg.threads))
    pairs = read_pairs(_path(cfg.real), _path(cfg.sim), int(cfg.max_taps), int(cfg.frame))
    train_taps, val_taps = split_taps(len(pairs), float(cfg.val_fraction), seed=int(cfg.seed))
    container = OmegaConf.to_container(cfg.translator, resolve=True)
    container["image_size"] = list(pairs.real.shape[1:])
    option = translator_option(container)
    pl.seed_everything(int(cfg.seed), workers=True, verbose=False)  # the initial weights too
    translator = build_translator(option)
    out = run_dir()
    out.mkdir(parents=True, exist_ok=True)
    shift = int(round(float(cfg.shift_augmentation) * min(pairs.real.shape[1:])))
    print(f"[touchlab translate] {option.name} on {len(train_taps)} train / {len(val_taps)} held-out pairs "
          f"(frame {pairs.frame}) of {pairs.real_path.name} -> {pairs.sim_path.name}; labels checked to pair: "
          f"{', '.join(pairs.checked_columns) or 'none shared'}")
    with tracked_run(cfg, "translate", run_name=f"translate-{pairs.real_path.stem}-{pairs.sim_path.stem}") as mlrun:
        began = time.perf_counter()
        translator, history = fit_translator(
            translator, PairedImages(pairs, train_taps, shift), PairedImages(pairs, val_taps), int(cfg.epochs),
            batch_size=int(cfg.batch_size), lr=float(cfg.lr), gradient_weight=float(cfg.gradient_weight),
            seed=int(cfg.seed), accelerator=str(cfg.accelerator), report=_epoch_reporter(int(cfg.epochs), mlrun))
        seconds = time.perf_counter() - began
        metrics = held_out_distances(translator, pairs, val_taps)
        metrics |= {"train_seconds": seconds, "seconds_per_epoch": float(np.mean(history.seconds)),
                    "best_epoch": float(history.best_epoch), "train_pairs": float(len(train_taps)),
                    "held_out_pairs": float(len(val_taps))}
        shown = val_taps[:int(cfg.examples)]
        figure = translation_examples(pairs.real[shown], translator.translate(pairs.real[shown]), pairs.sim[shown],
                                      shown)
        log_figure(figure, "translation_examples.png", local_dir=out)
        path = save_translator(translator, option, out / FILE, trained_on=_trained_on(pairs, train_taps, val_taps))
        if mlrun is not None:
            import mlflow

            mlflow.log_metrics(metrics)
            mlflow.log_artifact(str(path), artifact_path="translator")
    _report(metrics, history, path, out, mlrun)
    return path


def held_out_distances(translator: ImageTranslator, pairs: Pairs, taps: np.ndarray) -> dict[str, float]:
    """Grey-level distance and pin IoU to the sim images of the held-out ``taps``: of the real images (before)
    and of their translations (after)."""
    real, sim = pairs.real[taps], pairs.sim[taps]
    translated = translator.translate(real)
    before, after = grey_distance(real, sim), grey_distance(translated, sim)
    return {"distance_before": before, "distance_after": after,
            "distance_ratio": after / before if before > 0 else float("nan"),
            "pin_iou_before": pin_iou(real, sim), "pin_iou_after": pin_iou(translated, sim)}


def _path(value: object) -> Path:
    return Path(str(value)).expanduser().resolve()


def _trained_on(pairs: Pairs, train_taps: np.ndarray, val_taps: np.ndarray) -> dict:
    """What the translator file notes about its training data (plain values)."""
    return {"real": str(pairs.real_path), "sim": str(pairs.sim_path), "frame": pairs.frame,
            "train_taps": int(len(train_taps)), "held_out_taps": [int(t) for t in val_taps]}


def _epoch_reporter(epochs: int, mlrun: object) -> Callable[[int, History], None]:
    """Print each epoch's L1 (grey levels) and log it to the MLflow run as per-epoch metrics."""
    def report(epoch: int, history: History) -> None:
        train_l1, val_l1 = history.train_l1[-1], history.val_l1[-1]
        print(f"[touchlab translate] epoch {epoch:3d}/{epochs}  train L1 {255 * train_l1:6.2f}  "
              f"val L1 {255 * val_l1:6.2f} grey levels  ({history.seconds[-1]:.1f} s)", flush=True)
        if mlrun is not None:
            import mlflow

            mlflow.log_metrics({"train_l1": train_l1, "val_l1": val_l1}, step=epoch)
    return report


def _report(metrics: dict[str, float], history: History, path: Path, out: Path, mlrun: object) -> None:
    print(f"[touchlab translate] held-out image distance to sim: {metrics['distance_before']:.2f} grey levels "
          f"before -> {metrics['distance_after']:.2f} after translation (x{metrics['distance_ratio']:.2f}); "
          f"pin IoU {metrics['pin_iou_before']:.3f} -> {metrics['pin_iou_after']:.3f}")
    print(f"[touchlab translate] {len(history.seconds)} epochs in {metrics['train_seconds']:.0f} s "
          f"({metrics['seconds_per_epoch']:.1f} s/epoch), best epoch {history.best_epoch}; "
          f"real | translated | sim: {out / 'translation_examples.png'}")
    run_id = getattr(getattr(mlrun, "info", None), "run_id", None)
    print(f"[touchlab translate] translator: {path} (use it with translator_path={path})"
          + (f"; MLflow: runs:/{run_id}/translator/{FILE}" if run_id else ""))
