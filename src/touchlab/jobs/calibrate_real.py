"""``touchlab calibrate-real``: fit the fast sensor's constants to labelled real TacTip images (issue 28, sim-to-real).

The first ``taps`` (at most 200) labelled taps of ``reference_path`` are made by ``sensor`` at their
labelled poses and shears, exactly as ``touchlab collect poses_from=`` makes them (the frame read at the
labelled pose, passed through ``preprocess``), once per trial set of constants. Sim and real images are
compared by their pin fields and their blurred images (:mod:`touchlab.pin_images`), and the keys in
``fit`` (sensor keys, and ``threshold_offset``: the preprocessing's threshold offset) searched within
``bounds`` (bounded Powell, as ``touchlab calibrate``). The fitted sensor is written as the option
``<sensor>_real`` (the run folder, and with ``install=true`` the user's config folder); the distances
before and after go to the console, MLflow, ``taps.csv`` and a figure of a few taps (real | before | after).
"""
from __future__ import annotations

import csv
import dataclasses
import datetime
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf
from tqdm import tqdm

from touchlab.calibration import minimise_bounded
from touchlab.dataset import open_dataset
from touchlab.errors import TouchlabError
from touchlab.files import atomic_open, atomic_write_text
from touchlab.jobs.calibrate import calibrated_option, install, option_name, sensor_file
from touchlab.jobs.collect import (SourcePoses, check_reachable, preprocessing, record_tap, source_poses,
                                   spanned_config, tap_target)
from touchlab.pin_images import Distances, ImageComparison, ImageFeatures
from touchlab.plugins import build_kind
from touchlab.rig import build_rig
from touchlab.schema import THRESHOLD_OFFSET, check_config
from touchlab.sensor.preprocess import Preprocess
from touchlab.tracking import log_figure, run_dir, tracked_run

OPTION_SUFFIX = "_real"
FITTED_FILE = "fitted.json"  # the fitted sensor keys and the preprocessing they were fitted with, for scripts
LABELS_SHOWN = ("pose_z", "pose_Rx", "pose_Ry", "shear_x", "shear_y", "shear_Rz")  # the CSV's label columns


def reference_images(path: Path, taps: int, size: tuple[int, int]) -> np.ndarray:
    """The first ``taps`` images ``(taps, H, W)`` of the dataset at ``path``, each tap's middle frame (the one
    read at its labelled pose); refused unless they are grey and of the preprocessing's ``size``."""
    with open_dataset(path) as data:
        if data.channels != 1 or tuple(data.image_shape) != tuple(size):
            raise TouchlabError(f"reference_path={path} holds {'×'.join(map(str, data.image_shape))} images with "
                                f"{data.channels} channel(s), but preprocess.size={list(size)} makes grey ones of "
                                "that size for the sim; set preprocess.size to the reference's image size")
        return np.asarray(data.images[:taps, data.frames // 2])


def rest_taps(depths: np.ndarray, count: int) -> tuple[int, ...]:
    """The ``count`` shallowest taps (labelled depth), each set's rest pins are taken from (ties by index)."""
    return tuple(int(k) for k in np.argsort(depths, kind="stable")[:count])


def objective(distances: Distances, start: Distances, weights: dict[str, float]) -> float:
    """What the fit minimises: each distance over its value before the fit, weighted."""
    terms = {"pin_field": (distances.pooled_field_error, start.pooled_field_error),
             "image": (distances.mean_image, start.mean_image)}
    return float(sum(weights[k] * (value / base if base > 0 else value) for k, (value, base) in terms.items()
                     if weights[k] > 0))


def run(cfg: DictConfig) -> dict[str, float]:
    check_config("calibrate-real", cfg)
    process = preprocessing(cfg)
    if process is None:
        raise TouchlabError("preprocess=null: calibrate-real compares the sim's images with real ones through a "
                            "real TacTip's preprocessing; give preprocess={crop: [...], threshold: [...], size: [...]}")
    source = source_poses(cfg, cfg.reference_path, where="reference_path")
    taps = int(cfg.taps)
    if taps > len(source):
        raise TouchlabError(f"taps={taps}, but reference_path={source.path} holds {len(source)} taps; pass "
                            f"taps={len(source)} or fewer")
    real = reference_images(source.path, taps, process.size)
    targets = [tap_target(cfg, k, source) for k in range(taps)]
    compare = ImageComparison(float(cfg.compare.radius_px), float(cfg.compare.grid_step_px),
                              float(cfg.compare.blur_px), rest_taps(source.values["pose_z"][:taps],
                                                                    min(int(cfg.compare.rest_taps), taps)))
    real_features = compare.features(real)
    fitted_keys = [str(k) for k in cfg.fit]
    sensor_keys = [k for k in fitted_keys if k != THRESHOLD_OFFSET]
    weights = {k: float(cfg.weights[k]) for k in ("pin_field", "image")}
    if not any(weights.values()):
        raise TouchlabError("weights: pin_field and image are both 0, so nothing would be fitted; give one a weight > 0")
    out = run_dir()
    out.mkdir(parents=True, exist_ok=True)
    name = option_name(cfg, OPTION_SUFFIX)
    with tracked_run(cfg, "calibrate-real", run_name=f"calibrate-real-{cfg.sensor.name}") as mlrun, \
            build_rig(cfg) as rig:
        try:
            check_reachable(spanned_config(cfg, source), rig)
        except TouchlabError as exc:
            raise TouchlabError(f"reference_path={source.path}: its taps cannot all be made here: {exc}") from None
        motion = build_kind("motion", cfg.motion)
        index = rig.object.contour.index_facing(math.radians(float(cfg.contour_angle_deg)))

        def render(values: dict[str, float]) -> np.ndarray:
            """Every tap's sim image with these constants: collect's paired tap, its frame at the labelled pose."""
            sensor = rig.build_sensor(OmegaConf.merge(cfg.sensor, {k: values[k] for k in sensor_keys}))
            chain = process if THRESHOLD_OFFSET not in values else dataclasses.replace(
                process, threshold_offset=float(values[THRESHOLD_OFFSET]))
            try:
                images = []
                for k, target in enumerate(targets):
                    sensor.reset(seed=int(cfg.seed) * 1_000_003 + k)
                    kept, _ = record_tap(rig, motion, sensor, index, target, "read", 1, chain)
                    images.append(kept[0])
                return np.stack(images)
            finally:
                sensor.close()

        start = {k: _current(cfg, process, k) for k in fitted_keys}
        began = time.perf_counter()
        before_images = render(start)
        render_seconds = time.perf_counter() - began
        before_features = compare.features(before_images)
        before = compare.distances(real_features, before_features)

        def score(values: dict[str, float]) -> tuple[float, tuple[np.ndarray, ImageFeatures, Distances]]:
            images = render(values)
            features = compare.features(images)
            distances = compare.distances(real_features, features)
            return objective(distances, before, weights), (images, features, distances)

        bounds = {k: (float(cfg.bounds[k][0]), float(cfg.bounds[k][1])) for k in fitted_keys}
        bar = tqdm(total=int(cfg.max_evaluations), desc="fit", unit="trial")

        def progress(count: int, best: float) -> None:
            bar.n = min(count, bar.total)
            bar.set_postfix(objective=f"{best:.3f}")
            bar.refresh()

        fit_began = time.perf_counter()
        values, best, (after_images, after_features, after), evaluations = minimise_bounded(
            score, start, bounds, int(cfg.max_evaluations), progress)
        fit_seconds = time.perf_counter() - fit_began
        bar.close()
        metrics = _metrics(before, after, objective(before, before, weights), best, real_features.tracked,
                           before_features.tracked, after_features.tracked)
        metrics.update({f"fitted_{k}": v for k, v in values.items()})
        metrics.update({"evaluations": float(evaluations), "render_seconds": render_seconds,
                        "seconds_per_evaluation": fit_seconds / max(evaluations, 1)})
        chain = _fitted_preprocess(cfg, values)
        carried = _carried_keys(cfg, sensor_keys)
        option_text = calibrated_option(cfg, {k: values[k] for k in sensor_keys},
                                        _provenance(cfg, metrics, mlrun, chain), name, carried,
                                        "bounds and taps: the calibrate-real config")
        yaml_path = atomic_write_text(out / f"{name}.yaml", option_text)
        atomic_write_text(out / FITTED_FILE, json.dumps({"sensor": {k: values[k] for k in sensor_keys},
                                                         "preprocess": chain}, indent=1) + "\n")
        _write_taps_csv(out / "taps.csv", source, taps, before, after)
        from touchlab.plots import image_rows

        shown = _shown(taps, int(cfg.shown_taps))
        if shown:
            rows = [(_tap_title(source, k), [("real", real[k]),
                                             (f"sim before ({before.image[k]:.3f})", before_images[k]),
                                             (f"sim after ({after.image[k]:.3f})", after_images[k])]) for k in shown]
            log_figure(image_rows(rows), "real_vs_sim.png", local_dir=out)
        installed = install(cfg, option_text, name) if cfg.install else None
        if mlrun is not None:
            import mlflow

            mlflow.log_metrics(metrics)
            mlflow.log_artifact(str(out / "taps.csv"))
            mlflow.log_artifact(str(yaml_path))
    print(f"[touchlab calibrate-real] {taps} labelled taps of {source.path} made by {cfg.sensor.name} "
          f"({render_seconds:.1f} s for all of them, {metrics['seconds_per_evaluation']:.1f} s a trial); "
          f"{evaluations} trials")
    print(f"[touchlab calibrate-real] pin field: cosine {before.mean_cosine:.3f} -> {after.mean_cosine:.3f}, error "
          f"{before.pooled_field_error:.3f} -> {after.pooled_field_error:.3f}; blurred image distance "
          f"{before.mean_image:.4f} -> {after.mean_image:.4f}; objective {metrics['objective_before']:.3f} -> "
          f"{best:.3f} (pins tracked: real {metrics['tracked_real']:.2f}, sim {metrics['tracked_before']:.2f} -> "
          f"{metrics['tracked_after']:.2f})")
    print("[touchlab calibrate-real] fitted: " + ", ".join(f"{k}={v:.4g}" for k, v in values.items()))
    print(f"[touchlab calibrate-real] wrote the sensor option {name}: {yaml_path}"
          + (f" and {installed}" if installed else "") + f"; per-tap distances: {out / 'taps.csv'}")
    print(f"[touchlab calibrate-real] collect with it: touchlab collect sensor={name} "
          f"'preprocess={_flow(chain)}'" + (f" --config-dir {installed.parent.parent}" if installed else ""))
    return metrics


def _current(cfg: DictConfig, process: Preprocess, key: str) -> float:
    """The value a fitted key has before the fit: the sensor's, or the preprocessing's threshold offset."""
    return float(process.threshold_offset) if key == THRESHOLD_OFFSET else float(cfg.sensor[key])


def _fitted_preprocess(cfg: DictConfig, values: dict[str, float]) -> dict[str, Any]:
    """``preprocess`` as plain data, its threshold offset the fitted one when it was fitted."""
    chain = OmegaConf.to_container(cfg.preprocess, resolve=True)
    if THRESHOLD_OFFSET in values:
        chain["threshold"] = [chain["threshold"][0], round(values[THRESHOLD_OFFSET], 2)]
    return chain


def _flow(value: Any) -> str:
    """A plain mapping as a one-line Hydra override value: ``{crop:[50,50,320,320],threshold:[61,5]}``."""
    if isinstance(value, dict):
        return "{" + ",".join(f"{k}:{_flow(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ",".join(_flow(v) for v in value) + "]"
    return f"{value:g}" if isinstance(value, float) else json.dumps(value)


def _carried_keys(cfg: DictConfig, fitted: list[str]) -> dict[str, Any]:
    """The sensor keys this config sets otherwise than the sensor's file (the real look: image_size,
    pin_rings, ...), which the fit was made with, so the written option carries them."""
    path = sensor_file(cfg)
    if path is None:
        return {}
    stored = OmegaConf.load(path)
    current = OmegaConf.to_container(cfg.sensor, resolve=True)
    return {k: v for k, v in current.items() if k not in fitted and k != "name" and not k.startswith("_")
            and k in stored and OmegaConf.to_container(OmegaConf.create({"v": stored[k]}))["v"] != v}


def _metrics(before: Distances, after: Distances, objective_before: float, objective_after: float,
             tracked_real: np.ndarray, tracked_before: np.ndarray, tracked_after: np.ndarray) -> dict[str, float]:
    """The distances before and after, the objective, and the share of rest pins tracked per tap (means)."""
    return {"cosine_before": before.mean_cosine, "cosine_after": after.mean_cosine,
            "field_error_before": before.pooled_field_error, "field_error_after": after.pooled_field_error,
            "image_distance_before": before.mean_image, "image_distance_after": after.mean_image,
            "objective_before": objective_before, "objective_after": objective_after,
            "tracked_real": float(np.mean(tracked_real)), "tracked_before": float(np.mean(tracked_before)),
            "tracked_after": float(np.mean(tracked_after))}


def _provenance(cfg: DictConfig, metrics: dict[str, float], mlrun: object, chain: dict[str, Any]) -> str:
    run_id = getattr(getattr(mlrun, "info", None), "run_id", None)
    return (f"calibrated to the labelled images of {cfg.reference_path} ({cfg.taps} taps) by touchlab "
            f"calibrate-real on {datetime.date.today()}{f' (MLflow run {run_id})' if run_id else ''}: blurred "
            f"image distance {metrics['image_distance_before']:.4f} -> {metrics['image_distance_after']:.4f}, pin-field "
            f"error {metrics['field_error_before']:.3f} -> {metrics['field_error_after']:.3f}; collect with "
            f"preprocess={_flow(chain)}")


def _shown(taps: int, count: int) -> list[int]:
    """Up to ``count`` taps spread over the set."""
    return sorted({int(round(k)) for k in np.linspace(0, taps - 1, min(count, taps))}) if count else []


def _tap_title(source: SourcePoses, k: int) -> str:
    row = source.row(k)
    return f"tap {k}: z {row['pose_z']:.1f} mm, Rx {row['pose_Rx']:.0f}°, Ry {row['pose_Ry']:.0f}°"


def _write_taps_csv(path: Path, source: SourcePoses, taps: int, before: Distances, after: Distances) -> None:
    """One row per tap: its labels, then pin-field cosine, field error and image distance before and after."""
    labels = [name for name in LABELS_SHOWN if name in source.values]
    columns = (before.cosine, after.cosine, before.field_error, after.field_error, before.image, after.image)
    with atomic_open(path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["tap", *labels, "cosine_before", "cosine_after", "field_error_before", "field_error_after",
                         "image_distance_before", "image_distance_after"])
        for k in range(taps):
            writer.writerow([k, *(f"{source.values[n][k]:g}" for n in labels),
                             *("" if np.isnan(col[k]) else f"{col[k]:.4f}" for col in columns)])
