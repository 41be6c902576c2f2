"""``touchlab evaluate``: prediction errors of a trained model on a test dataset, with the paper's plots.

Every number is per target of the task (``task=edge_2d`` by default, the model's task must match):
``mae_<name>_<unit>`` over all frames and ``central_mae_<name>_<unit>`` in the task's central band. A model
with a Gaussian head (``model.head=gaussian``) adds how well its σ tells its error (:func:`uncertainty_metrics`).
"""
from __future__ import annotations

import csv
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from omegaconf import DictConfig

from touchlab.dataset import open_dataset
from touchlab.device import place_model
from touchlab.errors import TouchlabError
from touchlab.files import atomic_open
from touchlab.model.base import EdgePoseModel
from touchlab.model.ensemble import combine_members
from touchlab.model.store import load_model
from touchlab.schema import check_config
from touchlab.task import Task, task_of
from touchlab.tracking import log_figure, run_dir, tracked_run
from touchlab.translation.translated import with_translator


@dataclass(frozen=True)
class Errors:
    """Per-frame truth and prediction ``[frames, targets]`` (tap-major, ``frames_per_tap`` frames each) of
    ``task``'s targets, and the summary numbers; ``central_band_mm`` bounds |true central target|."""

    true: np.ndarray
    pred: np.ndarray
    central_band_mm: float
    frames_per_tap: int = 1
    task: Task = field(default_factory=lambda: task_of(None))

    @property
    def err(self) -> np.ndarray:
        """Prediction − truth per target, angles that wrap brought into [-180, 180)."""
        return self.task.error(self.pred, self.true)

    @property
    def central(self) -> np.ndarray:
        """Frames in the task's central band."""
        return self.task.central_mask(self.true, self.central_band_mm)

    def summary(self) -> dict[str, float]:
        """``mae_<name>_<unit>`` and ``central_mae_<name>_<unit>`` of every target, and the frame counts."""
        central = self.central
        abs_err = np.abs(self.err)
        out = {f"mae_{key}": float(abs_err[:, k].mean()) for k, key in enumerate(self.task.keys)}
        out |= {f"central_mae_{key}": float(abs_err[central, k].mean()) if central.any() else float("nan")
                for k, key in enumerate(self.task.keys)}
        return out | {"frames": float(len(self.true)), "central_frames": float(central.sum())}

    def by_frame(self) -> dict[str, np.ndarray]:
        """Central-band error of the central target (edge_2d: r) at each frame position of a tap (0 = first
        kept frame): mean (``bias_<name>_<unit>``) and MAE (``mae_<name>_<unit>``).

        A sensor whose frames differ on a tap's way down and way up at the same depth shows here as
        biases of opposite sign at the two ends, though the tap's mean error may be small.
        """
        n, k = self.frames_per_tap, self.task.central_index
        key = self.task.keys[k]
        err = self.err[:, k].reshape(-1, n)
        central = self.central.reshape(-1, n)[:, 0]
        if not central.any():
            return {f"bias_{key}": np.full(n, np.nan), f"mae_{key}": np.full(n, np.nan)}
        return {f"bias_{key}": err[central].mean(0), f"mae_{key}": np.abs(err[central]).mean(0)}


_shared_test_sets: dict[tuple, tuple[np.ndarray, np.ndarray]] | None = None


@contextmanager
def sharing_test_sets() -> Iterator[None]:
    """Inside the block every test file is read once: ``reproduce`` evaluates each of its models on the
    same test taps, and reading them (~1 s per 200 taps here) is then done once, not once per model."""
    global _shared_test_sets
    previous, _shared_test_sets = _shared_test_sets, {}
    try:
        yield
    finally:
        _shared_test_sets = previous


def load_test_set(path: Path, task: Task | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The task's targets ``[taps, targets]`` and the images ``[taps, frames, ...]`` of the dataset at ``path``
    (from memory inside :func:`sharing_test_sets` when this file, unchanged, was read before)."""
    key = None
    if _shared_test_sets is not None:
        stat = Path(path).stat()
        key = (str(Path(path).resolve()), stat.st_mtime_ns, stat.st_size, tuple(task_of(task).keys))
        if key in _shared_test_sets:
            return _shared_test_sets[key]
    with open_dataset(path) as data:
        loaded = data.targets(task), data.load_images()
    if key is not None:
        _shared_test_sets[key] = loaded
    return loaded


def predict_dataset(model: EdgePoseModel, path: Path, batch_size: int = 512,
                    task: Task | None = None) -> tuple[np.ndarray, np.ndarray, int]:
    """True targets of ``task`` (default edge_2d: r_mm, theta_deg) for every frame of every tap in the dataset
    at ``path``, tap by tap, each member's prediction of them (``[members, frames, targets]``; one member
    unless ``model`` is an ensemble), and the frames per tap."""
    targets, images = load_test_set(path, task)
    n_taps, n_frames = images.shape[:2]
    flat = images.reshape(n_taps * n_frames, *images.shape[2:])
    preds = np.concatenate([model.predict_members(flat[i:i + batch_size])
                            for i in range(0, len(flat), batch_size)], axis=1)
    return np.repeat(targets, n_frames, axis=0), preds, n_frames


def ensemble_metrics(true: np.ndarray, members: np.ndarray, central_band_mm: float,
                     task: Task | None = None) -> dict[str, float]:
    """Each member's central-band MAE per target and how far the members disagree (std over the members
    of each target, mean over the central band): the part of a single model's error that is its own."""
    task = task_of(task)
    central = task.central_mask(true, central_band_mm)
    out = {"ensemble_size": float(len(members))}
    if not central.any():
        return out
    for k, pred in enumerate(members):
        abs_err = np.abs(task.error(pred, true))[central]
        out |= {f"member{k}_central_mae_{key}": float(abs_err[:, j].mean()) for j, key in enumerate(task.keys)}
    deviation = task.error(members, combine_members(members, task)[None])[:, central]
    spread = np.sqrt((deviation ** 2).mean(axis=0)).mean(axis=0)
    out |= {f"central_member_spread_{key}": float(spread[j]) for j, key in enumerate(task.keys)}
    return out


def predict_std(model: EdgePoseModel, path: Path, batch_size: int = 512, task: Task | None = None) -> np.ndarray:
    """A Gaussian model's σ ``[frames, targets]`` for every frame of the dataset at ``path``, in
    :func:`predict_dataset`'s order."""
    _, images = load_test_set(path, task)
    flat = images.reshape(-1, *images.shape[2:])
    return np.concatenate([model.predict_with_std(flat[i:i + batch_size])[1] for i in range(0, len(flat), batch_size)])


def uncertainty_metrics(err: np.ndarray, std: np.ndarray, task: Task) -> dict[str, float]:
    """How well a predicted σ tells the error ``err`` (both ``[frames, targets]``), per target: ``mean_std_<key>``,
    ``coverage_1sigma_<key>`` (the fraction of frames with |error| ≤ σ: 0.683 for a calibrated Gaussian) and
    ``std_error_corr_<key>`` (the correlation of σ with |error| over the frames: > 0 when σ tracks it)."""
    out = {}
    for k, key in enumerate(task.keys):
        abs_err, sigma = np.abs(err[:, k]), std[:, k]
        varies = len(sigma) > 1 and sigma.std() > 0 and abs_err.std() > 0
        tracks = np.corrcoef(sigma, abs_err)[0, 1] if varies else float("nan")
        out |= {f"mean_std_{key}": float(sigma.mean()), f"coverage_1sigma_{key}": float(np.mean(abs_err <= sigma)),
                f"std_error_corr_{key}": float(tracks)}
    return out


def check_task(model: EdgePoseModel, task: Task) -> None:
    """The model must predict the task's targets: a model of another task is one clear error."""
    if not model.task.same_targets(task):
        raise TouchlabError(f"the model predicts {model.task.describe()}, not {task.describe()}; "
                            f"evaluate it with task={model.task.name}")


def test_path(cfg: DictConfig) -> Path:
    if cfg.get("path"):
        return Path(str(cfg.path)).expanduser().resolve()
    return Path(str(cfg.datasets_dir)) / f"{cfg.dataset}.h5"


def evaluate(model: EdgePoseModel, path: Path, cfg: DictConfig, out: Path) -> dict[str, float]:
    """Errors, plots and a per-frame CSV in ``out``; everything logged to the active MLflow run."""
    from touchlab.plots import error_against_r, error_heatmaps

    task = task_of(cfg.get("task"))
    check_task(model, task)
    band = float(cfg.central_band_mm)
    true, members, frames = predict_dataset(model, path, int(cfg.batch_size), task)
    pred = combine_members(members, task)
    errors = Errors(true, pred, band, frames, task)
    metrics = errors.summary()
    if len(members) > 1:
        metrics.update(ensemble_metrics(true, members, band, task))
    std = predict_std(model, path, int(cfg.batch_size), task) if model.has_std else None
    if std is not None:
        metrics.update(uncertainty_metrics(errors.err, std, task))
    for name, values in errors.by_frame().items():
        metrics.update({f"central_{name}_frame{k}": float(v) for k, v in enumerate(values)})
    figures = {
        "error_heatmaps.png": error_heatmaps(task, true, errors.err),
        "error_vs_r.png": error_against_r(task, true, errors.err, int(cfg.moving_average_points), band),
    }
    for name, fig in figures.items():
        log_figure(fig, name, local_dir=out)
    csv_path = out / "predictions.csv"
    with atomic_open(csv_path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["tap", "frame", *(f"true_{k}" for k in task.keys), *(f"pred_{k}" for k in task.keys),
                         *(f"std_{k}" for k in task.keys if std is not None)])
        taps, frame = np.divmod(np.arange(len(true)), frames)
        rows = np.column_stack([true, pred, *([] if std is None else [std])]).round(4).tolist()
        writer.writerows([[int(t), int(f), *row] for t, f, row in zip(taps, frame, rows)])
    import mlflow

    if mlflow.active_run() is not None:
        mlflow.log_metrics(metrics)
        mlflow.log_artifact(str(csv_path))
    return metrics


def run(cfg: DictConfig) -> dict[str, float]:
    check_config("evaluate", cfg)
    model = load_model(cfg.model_path)
    kind = f"ensemble{len(model.members)}" if len(model.members) > 1 else type(model).__name__
    translator = cfg.get("translator_path")
    model = place_model(with_translator(model, translator), cfg.get("device"), cfg.get("precision", 32))
    path = test_path(cfg)
    label = cfg.get("label") or f"evaluate-{kind}{'-translated' if translator else ''}-{path.stem}"
    out = run_dir()
    out.mkdir(parents=True, exist_ok=True)
    task = task_of(cfg.get("task"))
    with tracked_run(cfg, "evaluate", run_name=label) as mlrun:
        if translator and mlrun is not None:
            import mlflow

            mlflow.set_tag("touchlab.translator", str(translator))
        metrics = evaluate(model, path, cfg, out)
    if translator:
        print(f"[touchlab evaluate] every image was translated by {translator} before the model read it")
    central = task.targets[task.central_index]
    print(f"[touchlab evaluate] {path.name}, {task.describe()}: MAE {task.format_metrics(metrics, 'mae_')}; "
          f"central band (|{central.name}| ≤ {cfg.central_band_mm} {central.unit}): "
          f"{task.format_metrics(metrics, 'central_mae_')}")
    if len(model.members) > 1:
        nan = float("nan")
        alone = " ".join(f"{metrics.get(f'member{k}_central_mae_{central.key}', nan):.3f}"
                         for k in range(len(model.members)))
        print(f"[touchlab evaluate] mean of {len(model.members)} models; each alone, central {central.name}: "
              f"{alone} {central.unit}; their spread: {task.format_metrics(metrics, 'central_member_spread_')}")
    if model.has_std:
        print(f"[touchlab evaluate] Gaussian σ: mean {task.format_metrics(metrics, 'mean_std_')}; within ±1σ "
              f"(0.68 if calibrated): " + ", ".join(f"{t.symbol} {metrics[f'coverage_1sigma_{t.key}']:.2f}"
                                                    for t in task.targets)
              + "; correlation of σ with |error|: " + ", ".join(f"{t.symbol} {metrics[f'std_error_corr_{t.key}']:.2f}"
                                                               for t in task.targets))
    if errors_by_frame := {k: v for k, v in metrics.items() if k.startswith(f"central_bias_{central.key}_frame")}:
        print(f"[touchlab evaluate] central {central.name} bias by frame of the tap (first to last kept, "
              f"{central.unit}): " + " ".join(f"{v:+.2f}" for v in errors_by_frame.values()))
    print(f"[touchlab evaluate] plots and predictions.csv in {out}")
    return metrics
