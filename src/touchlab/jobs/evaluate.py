"""``touchlab evaluate``: prediction errors of a trained model on a test dataset, with the paper's plots."""
from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from omegaconf import DictConfig

from touchlab.dataset import open_dataset
from touchlab.files import atomic_open
from touchlab.model.base import EdgePoseModel
from touchlab.model.ensemble import EnsembleModel, member_predictions
from touchlab.model.store import load_model
from touchlab.tracking import log_figure, run_dir, tracked_run
from touchlab.validate import check_number


@dataclass(frozen=True)
class Errors:
    """Per-frame truth and prediction (tap-major, ``frames_per_tap`` frames each), and the summary numbers."""

    true: np.ndarray
    pred: np.ndarray
    central_band_mm: float
    frames_per_tap: int = 1

    @property
    def err(self) -> np.ndarray:
        return self.pred - self.true

    def summary(self) -> dict[str, float]:
        central = np.abs(self.true[:, 0]) <= self.central_band_mm
        abs_err = np.abs(self.err)
        return {
            "mae_r_mm": float(abs_err[:, 0].mean()),
            "mae_theta_deg": float(abs_err[:, 1].mean()),
            "central_mae_r_mm": float(abs_err[central, 0].mean()) if central.any() else float("nan"),
            "central_mae_theta_deg": float(abs_err[central, 1].mean()) if central.any() else float("nan"),
            "frames": float(len(self.true)),
            "central_frames": float(central.sum()),
        }

    def by_frame(self) -> dict[str, np.ndarray]:
        """Central-band r error at each frame position of a tap (0 = first kept frame): mean (bias) and MAE.

        A sensor whose frames differ on a tap's way down and way up at the same depth shows here as
        biases of opposite sign at the two ends, though the tap's mean error may be small.
        """
        n = self.frames_per_tap
        err = self.err[:, 0].reshape(-1, n)
        central = (np.abs(self.true[:, 0]) <= self.central_band_mm).reshape(-1, n)[:, 0]
        if not central.any():
            return {"bias_r_mm": np.full(n, np.nan), "mae_r_mm": np.full(n, np.nan)}
        return {"bias_r_mm": err[central].mean(0), "mae_r_mm": np.abs(err[central]).mean(0)}


def predict_dataset(model: EdgePoseModel, path: Path,
                    batch_size: int = 512) -> tuple[np.ndarray, np.ndarray, int]:
    """True (r_mm, theta_deg) for every frame of every tap in the dataset at ``path``, tap by tap, each
    member's prediction of it (``[members, frames, 2]``; one member unless ``model`` is an ensemble),
    and the frames per tap."""
    with open_dataset(path) as data:
        images = data.load_images()
        targets = data.targets()
    n_taps, n_frames = images.shape[:2]
    flat = images.reshape(n_taps * n_frames, *images.shape[2:])
    preds = np.concatenate([member_predictions(model, flat[i:i + batch_size])
                            for i in range(0, len(flat), batch_size)], axis=1)
    return np.repeat(targets, n_frames, axis=0), preds, n_frames


def ensemble_metrics(true: np.ndarray, members: np.ndarray, central_band_mm: float) -> dict[str, float]:
    """Each member's central-band MAE and how far the members disagree (std of r and θ over the members,
    mean over the central band): the part of a single model's error that is its own."""
    central = np.abs(true[:, 0]) <= central_band_mm
    out = {"ensemble_size": float(len(members))}
    if not central.any():
        return out
    for k, pred in enumerate(members):
        abs_err = np.abs(pred - true)[central]
        out[f"member{k}_central_mae_r_mm"] = float(abs_err[:, 0].mean())
        out[f"member{k}_central_mae_theta_deg"] = float(abs_err[:, 1].mean())
    spread = members[:, central].std(axis=0).mean(axis=0)
    out["central_member_spread_r_mm"], out["central_member_spread_theta_deg"] = float(spread[0]), float(spread[1])
    return out


def validate(cfg: DictConfig) -> None:
    """The job's numeric keys in range, before the model and the dataset are loaded."""
    check_number("central_band_mm", cfg.central_band_mm, 0, open_lo=True)
    check_number("moving_average_points", cfg.moving_average_points, 1, integer=True)
    check_number("batch_size", cfg.batch_size, 1, integer=True)


def test_path(cfg: DictConfig) -> Path:
    if cfg.get("path"):
        return Path(str(cfg.path)).expanduser().resolve()
    return Path(str(cfg.datasets_dir)) / f"{cfg.dataset}.h5"


def evaluate(model: EdgePoseModel, path: Path, cfg: DictConfig, out: Path) -> dict[str, float]:
    """Errors, plots and a per-frame CSV in ``out``; everything logged to the active MLflow run."""
    from touchlab.plots import error_against_r, error_heatmaps

    true, members, frames = predict_dataset(model, path, int(cfg.batch_size))
    pred = EnsembleModel.combine(members)
    errors = Errors(true, pred, float(cfg.central_band_mm), frames)
    metrics = errors.summary()
    if len(members) > 1:
        metrics.update(ensemble_metrics(true, members, float(cfg.central_band_mm)))
    for name, values in errors.by_frame().items():
        metrics.update({f"central_{name}_frame{k}": float(v) for k, v in enumerate(values)})
    err = errors.err
    figures = {
        "error_heatmaps.png": error_heatmaps(true[:, 0], true[:, 1], err[:, 0], err[:, 1]),
        "error_vs_r.png": error_against_r(true[:, 0], err[:, 0], err[:, 1], int(cfg.moving_average_points)),
    }
    for name, fig in figures.items():
        log_figure(fig, name, local_dir=out)
    csv_path = out / "predictions.csv"
    with atomic_open(csv_path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["tap", "frame", "true_r_mm", "true_theta_deg", "pred_r_mm", "pred_theta_deg"])
        taps, frame = np.divmod(np.arange(len(true)), frames)
        rows = np.column_stack([true, pred]).round(4).tolist()
        writer.writerows([[int(t), int(f), *row] for t, f, row in zip(taps, frame, rows)])
    import mlflow

    if mlflow.active_run() is not None:
        mlflow.log_metrics(metrics)
        mlflow.log_artifact(str(csv_path))
    return metrics


def run(cfg: DictConfig) -> dict[str, float]:
    validate(cfg)
    model = load_model(cfg.model_path)
    path = test_path(cfg)
    kind = f"ensemble{len(model.members)}" if isinstance(model, EnsembleModel) else type(model).__name__
    label = cfg.get("label") or f"evaluate-{kind}-{path.stem}"
    out = run_dir()
    out.mkdir(parents=True, exist_ok=True)
    with tracked_run(cfg, "evaluate", run_name=label):
        metrics = evaluate(model, path, cfg, out)
    print(f"[touchlab evaluate] {path.name}: MAE r {metrics['mae_r_mm']:.3f} mm, θ {metrics['mae_theta_deg']:.2f}°; "
          f"central band (|r| ≤ {cfg.central_band_mm} mm): r {metrics['central_mae_r_mm']:.3f} mm, "
          f"θ {metrics['central_mae_theta_deg']:.2f}°")
    if isinstance(model, EnsembleModel):
        nan = float("nan")
        alone = " ".join(f"{metrics.get(f'member{k}_central_mae_r_mm', nan):.3f}" for k in range(len(model.members)))
        print(f"[touchlab evaluate] mean of {len(model.members)} models; each alone, central r: {alone} mm; "
              f"their spread: r {metrics.get('central_member_spread_r_mm', nan):.3f} mm")
    if errors_by_frame := {k: v for k, v in metrics.items() if k.startswith("central_bias_r_mm_frame")}:
        print("[touchlab evaluate] central r bias by frame of the tap (first to last kept, mm): "
              + " ".join(f"{v:+.2f}" for v in errors_by_frame.values()))
    print(f"[touchlab evaluate] plots and predictions.csv in {out}")
    return metrics
