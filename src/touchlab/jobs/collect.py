"""``touchlab collect``: random taps on an object's edge written tap by tap to an HDF5 dataset.

Each tap's (r, θ, roll, pitch) and sensor noise come from a generator seeded by (seed, tap index),
so a collection resumed after a crash produces exactly the dataset an uninterrupted one would.
``sensor_randomization`` gives each tap its own sensor constants (domain randomisation), drawn the
same reproducible way, so a model trained on them does not depend on the fast sensor's exact values.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from omegaconf import DictConfig, OmegaConf
from tqdm import tqdm

from touchlab.dataset import DatasetWriter
from touchlab.errors import TouchlabError
from touchlab.files import save_figure
from touchlab.motion import Tap, peak_frames
from touchlab.plugins import build
from touchlab.rig import build_rig
from touchlab.tracking import run_dir, tracked_run
from touchlab.validate import check_number, check_range

R_LIMIT_MM = 20.0  # |r| of a collected tap: further off the edge than the pad radius touches nothing


@dataclass(frozen=True)
class TapTarget:
    """Where one tap goes, relative to the edge (r m, θ rad) and the tilt jitter (rad)."""

    r: float
    theta: float
    roll: float
    pitch: float


def draw_target(cfg: DictConfig, tap_index: int) -> TapTarget:
    """The random pose of tap ``tap_index``, reproducible from (seed, index) alone."""
    rng = np.random.default_rng([int(cfg.seed), tap_index])
    r_lo, r_hi = check_range("r_range_mm", cfg.r_range_mm)
    t_lo, t_hi = check_range("theta_range_deg", cfg.theta_range_deg)
    jitter = float(cfg.tilt_jitter_deg)
    return TapTarget(
        r=rng.uniform(r_lo, r_hi) / 1e3,
        theta=math.radians(rng.uniform(t_lo, t_hi)),
        roll=math.radians(rng.uniform(-jitter, jitter)),
        pitch=math.radians(rng.uniform(-jitter, jitter)),
    )


def randomization_ranges(cfg: DictConfig) -> dict[str, tuple[float, float]]:
    """``sensor_randomization`` as {sensor key: (low, high)}, each key checked against the sensor's config."""
    spec = cfg.get("sensor_randomization") or {}
    if not isinstance(spec, (dict, DictConfig)):
        raise TouchlabError(f"sensor_randomization={spec!r} must map sensor keys to [low, high], "
                            "e.g. sensor_randomization={membrane_sigma_mm:[1.4,2.2]}")
    ranges = {}
    for key, bounds in spec.items():
        if key not in cfg.sensor or key.startswith("_"):
            raise TouchlabError(f"sensor_randomization.{key}: not a key of sensor={cfg.sensor.name}")
        current = cfg.sensor[key]
        if isinstance(current, bool) or not isinstance(current, (int, float)):
            raise TouchlabError(f"sensor_randomization.{key}: sensor.{key}={current!r} is not a number to vary")
        lo, hi = check_range(f"sensor_randomization.{key}", bounds)
        ranges[str(key)] = (lo, hi)
    return ranges


def draw_sensor(cfg: DictConfig, ranges: dict[str, tuple[float, float]], tap_index: int) -> dict[str, float]:
    """The sensor constants of tap ``tap_index`` (uniform in each range), reproducible from (seed, index)."""
    rng = np.random.default_rng([int(cfg.seed), tap_index, 1])  # a stream apart from the tap's pose
    return {key: float(rng.uniform(lo, hi)) for key, (lo, hi) in ranges.items()}


def sensor_yaml(sensor: DictConfig, ranges: dict[str, tuple[float, float]]) -> str:
    """The sensor config stored with a dataset, its randomised keys' ranges under ``randomized``."""
    container = OmegaConf.to_container(sensor, resolve=True)
    if ranges:
        container["randomized"] = {key: list(bounds) for key, bounds in ranges.items()}
    return OmegaConf.to_yaml(container)


def dataset_path(cfg: DictConfig) -> Path:
    """The dataset file this collection writes (``path`` or ``<datasets_dir>/<dataset>.h5``)."""
    if cfg.get("path"):
        return Path(str(cfg.path)).expanduser().resolve()
    return Path(str(cfg.datasets_dir)) / f"{cfg.dataset}.h5"


def validate(cfg: DictConfig) -> None:
    """Every numeric key of the job in its allowed range, before the rig is built or a file touched."""
    check_number("taps", cfg.taps, 1, integer=True)
    check_number("frames_kept", cfg.frames_kept, 1, integer=True)
    check_number("tilt_jitter_deg", cfg.tilt_jitter_deg, 0, 10)
    check_range("r_range_mm", cfg.r_range_mm, -R_LIMIT_MM, R_LIMIT_MM)
    check_range("theta_range_deg", cfg.theta_range_deg, -90, 90)
    check_number("contour_angle_deg", cfg.contour_angle_deg, -360, 360)
    check_number("preview_taps", cfg.preview_taps, 0, integer=True)
    check_number("seed", cfg.seed, 0, integer=True)
    randomization_ranges(cfg)


def run(cfg: DictConfig) -> Path:
    validate(cfg)
    path = dataset_path(cfg)
    if path.exists() and cfg.overwrite:
        path.unlink()
    elif path.exists() and not cfg.resume:
        raise TouchlabError(f"dataset {path} exists; pass resume=true to continue it, "
                            "overwrite=true to replace it, or choose another dataset=NAME")
    with tracked_run(cfg, "collect", run_name=f"collect-{cfg.dataset}") as mlrun, build_rig(cfg) as rig:
        tap = build(cfg.motion, Tap, kind="motion")
        ranges = randomization_ranges(cfg)
        contour = rig.object.contour
        index = contour.index_facing(math.radians(float(cfg.contour_angle_deg)))
        lifted = contour.edge_pose(index, 0.0, 0.0, rig.robot.surface_z + 0.01)
        rig.robot.move_to(lifted)
        rig.sensor.reset(seed=int(cfg.seed))
        attrs = {
            "reference_image": rig.sensor.read(),
            "config": OmegaConf.to_yaml(cfg, resolve=True),
            # the ranges count as part of the sensor: resuming with others would mix two sensors
            "sensor": sensor_yaml(cfg.sensor, ranges),
            "seed": int(cfg.seed),
            "object": rig.object.name,
            "contour_index": index,
        }
        writer = DatasetWriter(path, rig.sensor.image_shape, int(cfg.frames_kept), int(cfg.taps), attrs)
        with writer:
            start, total = writer.n_complete, int(cfg.taps)
            if start:
                print(f"[touchlab collect] resuming {path} at tap {start}/{total}")
            began = time.perf_counter()
            for k in tqdm(range(start, total), desc="collect", unit="tap", initial=start, total=total):
                target = draw_target(cfg, k)
                sensor = rig.sensor
                if ranges:  # domain randomisation: this tap's own sensor constants
                    sensor = rig.build_sensor(OmegaConf.merge(cfg.sensor, draw_sensor(cfg, ranges, k)))
                sensor.reset(seed=int(cfg.seed) * 1_000_003 + k)
                contact = contour.edge_pose(index, target.r, target.theta, 0.0, target.roll, target.pitch)
                result = tap.run(rig.robot, sensor, contact)
                if sensor is not rig.sensor:
                    sensor.close()
                kept, peak = peak_frames(result.frames, int(cfg.frames_kept), return_peak=True)
                depth = rig.robot.surface_z - result.poses[peak].z
                writer.write_tap(kept, {
                    "r_mm": target.r * 1e3, "theta_deg": math.degrees(target.theta),
                    "roll_deg": math.degrees(target.roll), "pitch_deg": math.degrees(target.pitch),
                    "depth_mm": depth * 1e3, "contour_index": index, "object": rig.object.name,
                })
            elapsed = time.perf_counter() - began
            done = total - start
        rate = done / elapsed if elapsed > 0 else float("nan")
        _log_results(cfg, path, mlrun, done, rate)
    print(f"[touchlab collect] {done} taps in {elapsed:.1f} s ({rate:.1f} taps/s) -> {path}")
    print(f"[touchlab collect] run dir: {run_dir()}")
    return path


def _log_results(cfg: DictConfig, path: Path, mlrun: object, done: int, rate: float) -> None:
    from touchlab.dataset import open_dataset
    from touchlab.plots import dataset_preview

    with open_dataset(path) as data:
        fig = dataset_preview(data, int(cfg.preview_taps))
        n = len(data)
    out = run_dir()
    if mlrun is None:
        save_figure(fig, out / "preview.png", dpi=110, bbox_inches="tight")
        return
    import mlflow

    from touchlab.tracking import log_figure

    log_figure(fig, "preview.png", local_dir=out)
    mlflow.log_metrics({"taps_collected": done, "taps_total": n, "taps_per_s": rate})
    mlflow.set_tag("touchlab.dataset", str(path))
