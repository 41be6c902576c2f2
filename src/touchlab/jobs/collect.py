"""``touchlab collect``: random taps on an object written tap by tap to an HDF5 dataset.

Each tap's pose comes from the task's collection ranges (``conf/task/*.yaml``: offset r, along-edge
y, depth z, roll, pitch and edge angle θ), its shear perturbation (when the task has one) and its
sensor noise from a generator seeded by (seed, tap index), so a collection resumed after a crash
produces exactly the dataset an uninterrupted one would. ``sensor_randomization`` gives each tap its
own sensor constants (domain randomisation: mechanics, pin jitter, dot size, blur, noise, brightness,
image scale and rotation) and ``preprocess.threshold_offset`` its own threshold offset, drawn the same
reproducible way and stored as the tap's ``rand_<key>`` label columns, so a model trained on them does
not depend on the fast sensor's exact values. ``preprocess`` passes every image through a
real TacTip's preprocessing (crop, adaptive threshold, circular mask, resize). ``poses_from`` takes
each tap's pose and shear from the labels of another dataset instead of drawing them (a *paired*
collection: tap i is the sim's image at that dataset's tap i, e.g. a real one's).
"""
from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from omegaconf import DictConfig, OmegaConf
from tqdm import tqdm

from touchlab.convention import sim_along_edge, sim_shear_offset, sim_tilt
from touchlab.dataset import (LABEL_COLUMNS, POSE_ALIASES, DatasetWriter, complete_taps, compress_tap, file_attrs,
                              label_column, open_dataset)
from touchlab.errors import TouchlabError
from touchlab.files import save_figure
from touchlab.jobs.collect_batch import BatchedTaps, batch_refusal
from touchlab.motion import Motion, peak_frames, peak_window
from touchlab.plugins import build_kind
from touchlab.pose import Pose
from touchlab.rig import Rig, build_rig
from touchlab.schema import check_config
from touchlab.sensor.base import PAD_RADIUS, SensorBackend
from touchlab.sensor.preprocess import Preprocess
from touchlab.task import task_of
from touchlab.tracking import run_dir, tracked_run
from touchlab.validate import check_number, check_range

MM = 1e-3
R_LIMIT_MM = PAD_RADIUS / MM  # |r| of a collected tap: further off the edge than the pad radius touches nothing
POSE_COMPONENTS = ("pose_x", "pose_y", "pose_z", "pose_Rx", "pose_Ry", "pose_Rz")
SHEAR_COMPONENTS = ("shear_x", "shear_y", "shear_z", "shear_Rx", "shear_Ry", "shear_Rz")
# The order the components are drawn in: r, θ, roll, pitch first, as the paper's collection drew them,
# so an edge_2d collection's taps are the same numbers for the same seed.
DRAW_ORDER = ("pose_x", "pose_Rz", "pose_Rx", "pose_Ry", "pose_z", "pose_y")
# Allowed collection range of each component (mm / deg): the tilt is capped by the sensor, the depth by the robot.
COMPONENT_LIMITS = {"x": (-R_LIMIT_MM, R_LIMIT_MM), "y": (-R_LIMIT_MM, R_LIMIT_MM), "z": (-10.0, 20.0),
                    "Rx": (-90.0, 90.0), "Ry": (-90.0, 90.0), "Rz": (-180.0, 180.0)}
# The dataset column of each pose component: touchlab's simulated datasets keep their legacy names (read
# back as aliases of the pose_* names, dataset.POSE_ALIASES); pose_y has no legacy name.
LEGACY_COLUMNS = {pose: legacy for legacy, pose in POSE_ALIASES.items()}
# collect keys that, when set, replace the task's ranges (the paper's names for them)
RANGE_OVERRIDES = {"r_range_mm": ("pose_x", -R_LIMIT_MM, R_LIMIT_MM), "theta_range_deg": ("pose_Rz", -90.0, 90.0)}
KEEP = ("peak", "read")
# sensor_randomization keys that vary the preprocessing rather than the sensor, and the drawn values' columns
PREPROCESS_RANDOMIZED = ("preprocess.threshold_offset",)
RANDOMIZED_PREFIX = "rand_"
PAPER_FRAMES_KEPT = 7  # frames around the peak of a tap at the paper's one depth (§III-C)
DEFAULT_TAPS = 2000  # taps=null without poses_from
TAP_SEED_STRIDE = 1_000_003  # tap k's sensor seed is seed·stride + k
SERIAL_BLOCK = 8  # taps a worker records per block on the one-image path


@dataclass(frozen=True)
class TapTarget:
    """One tap's labels (touchlab.convention): offset r and along-edge y (m), angle θ, ``roll`` and
    ``pitch`` the labels pose_Rx and pose_Ry (rad), the tip's depth below the top (m), and the shear
    perturbation (mm / deg by name); :meth:`sensor_tilt` and ``tap_poses`` turn them into the sim's motion."""

    r: float
    theta: float
    roll: float
    pitch: float
    depth: float = 0.0
    y: float = 0.0
    shear: dict[str, float] = field(default_factory=dict)

    def sensor_tilt(self) -> tuple[float, float]:
        """The sim sensor's (roll, pitch) in rad for this tap's labelled tilt."""
        return sim_tilt(self.roll, self.pitch)


def _ranges_of(where: str, spec: Any, components: tuple[str, ...], required: bool) -> dict[str, tuple[float, float]]:
    """``spec`` ({component: [low, high]}) checked: known names, each range in its component's limits."""
    if not isinstance(spec, (Mapping, DictConfig)):
        raise TouchlabError(f"{where}={spec!r} must map pose components to [low, high] (mm / deg)")
    unknown = [str(k) for k in spec if k not in components]
    if unknown:
        raise TouchlabError(f"{where}.{unknown[0]}: not a component; use {', '.join(components)}")
    missing = [c for c in components if c not in spec]
    if required and missing:
        raise TouchlabError(f"{where} lacks {', '.join(missing)}; give every one of {', '.join(components)}")
    ranges = {}
    for name in components:
        if name in spec:
            lo, hi = COMPONENT_LIMITS[name.split("_")[1]]
            ranges[name] = check_range(f"{where}.{name}", spec[name], lo, hi)
    return ranges


def collection_ranges(cfg: DictConfig) -> dict[str, tuple[float, float]]:
    """Every pose component's collection range (mm / deg): the task's, replaced by ``r_range_mm``,
    ``theta_range_deg`` and ``tilt_jitter_deg`` (roll and pitch in ±j) where those are set."""
    ranges = _ranges_of(f"task={cfg.task.name} ranges", cfg.task.ranges, POSE_COMPONENTS, required=True)
    for key, (component, lo, hi) in RANGE_OVERRIDES.items():
        if cfg.get(key) is not None:
            ranges[component] = check_range(key, cfg[key], lo, hi)
    if cfg.get("tilt_jitter_deg") is not None:
        jitter = check_number("tilt_jitter_deg", cfg.tilt_jitter_deg, 0, 10)
        ranges["pose_Rx"] = ranges["pose_Ry"] = (-jitter, jitter)
    return ranges


def shear_ranges(cfg: DictConfig) -> dict[str, tuple[float, float]]:
    """The task's shear perturbation ranges (mm / deg) by component; empty when the task has none."""
    spec = cfg.task.get("shear")
    if spec is None:
        return {}
    return _ranges_of(f"task={cfg.task.name} shear", spec, SHEAR_COMPONENTS, required=False)


def label_columns_for(cfg: DictConfig) -> dict[str, Any]:
    """The dataset's label columns: today's, plus pose_y when the task varies it and each shear component."""
    columns = dict(LABEL_COLUMNS)
    if collection_ranges(cfg)["pose_y"] != (0.0, 0.0):
        columns["pose_y"] = np.float64
    columns.update({name: np.float64 for name in shear_ranges(cfg)})
    return columns


def draw_target(cfg: DictConfig, tap_index: int, ranges: Mapping[str, tuple[float, float]] | None = None,
                shear_spans: Mapping[str, tuple[float, float]] | None = None) -> TapTarget:
    """The random pose of tap ``tap_index``, reproducible from (seed, index) alone; ``ranges`` and
    ``shear_spans``: ``collection_ranges(cfg)`` and ``shear_ranges(cfg)`` parsed once by the caller."""
    rng = np.random.default_rng([int(cfg.seed), tap_index])
    ranges = collection_ranges(cfg) if ranges is None else ranges
    shear_spans = shear_ranges(cfg) if shear_spans is None else shear_spans
    value = {name: rng.uniform(*ranges[name]) for name in DRAW_ORDER}
    shear = {name: float(rng.uniform(lo, hi)) for name, (lo, hi) in shear_spans.items()}
    return target_from_values({**value, **shear}, list(shear))


@dataclass(frozen=True)
class SourcePoses:
    """The pose and shear of every tap of a ``poses_from`` dataset (mm / deg by component, as draw_target
    draws them): ``values[component]`` is one value per tap."""

    path: Path
    values: dict[str, np.ndarray]

    def __len__(self) -> int:
        return len(next(iter(self.values.values())))

    def row(self, tap_index: int) -> dict[str, float]:
        """Tap ``tap_index``'s value of every component."""
        return {name: float(column[tap_index]) for name, column in self.values.items()}


def source_poses(cfg: DictConfig, path: str | Path, where: str = "poses_from") -> SourcePoses:
    """The labels of the dataset at ``path`` as the components ``cfg``'s task draws (pose_x read from pose_x or
    r_mm, and so on): refused, naming the column and the task, where it lacks one the task varies or has a
    shear component; a pose component the task keeps at one value is taken from it if present, else that value.
    A component the new dataset keeps no column of (pose_y the task keeps at 0, a shear the task has none of)
    must be 0 in every tap of the source, or its images would be at poses their labels do not say."""
    path = Path(str(path)).expanduser().resolve()
    if not path.is_file():
        raise TouchlabError(f"{where}={path} does not exist; pass a touchlab dataset file (one `touchlab collect` "
                            "or `touchlab import` wrote)")
    ranges, shear = collection_ranges(cfg), shear_ranges(cfg)
    with open_dataset(path) as data:
        labels = data.labels
    values = {}
    for name in DRAW_ORDER:
        lo, hi = ranges[name]
        try:
            values[name] = np.asarray(label_column(labels, name, f"{where}={path}"), dtype=np.float64)
        except TouchlabError as exc:
            if lo != hi:
                raise TouchlabError(f"{exc}; task={cfg.task.name} draws {name} ({lo:g} to {hi:g}), so every tap needs "
                                    "it: pass a dataset with that column, or a task that keeps it at one value") from None
            values[name] = np.full(len(next(iter(labels.values()))), lo)
    for name in shear:
        if name not in labels:
            raise TouchlabError(f"{where}={path} has no label column {name}, which task={cfg.task.name}'s shear "
                                f"draws; its columns are: {', '.join(sorted(labels))}. Pass a dataset with it, or "
                                f"a task without that shear component (task.shear)")
        values[name] = np.asarray(labels[name], dtype=np.float64)
    kept = label_columns_for(cfg)
    dropped = [name for name in ("pose_y", *SHEAR_COMPONENTS) if name not in kept and name in labels
               and np.asarray(labels[name]).dtype.kind == "f" and np.any(labels[name] != 0)]
    if dropped:
        raise TouchlabError(f"{where}={path} varies {', '.join(dropped)}, which task={cfg.task.name} keeps at 0, so "
                            "the new dataset would have no label of it; pass a task that draws it "
                            "(task.ranges.pose_y, task.shear)")
    return SourcePoses(path, values)


def target_from_values(value: Mapping[str, float], shear_names: Sequence[str]) -> TapTarget:
    """The TapTarget of one tap's component values (mm / deg): :func:`draw_target` builds its drawn values
    with it and a paired tap its source's, so a paired tap is where a drawn tap with those values would be."""
    return TapTarget(
        r=value["pose_x"] / 1e3,
        theta=math.radians(value["pose_Rz"]),
        roll=math.radians(value["pose_Rx"]),
        pitch=math.radians(value["pose_Ry"]),
        depth=value["pose_z"] / 1e3,
        y=value["pose_y"] / 1e3,
        shear={name: float(value[name]) for name in shear_names},
    )


def tap_target(cfg: DictConfig, tap_index: int, source: SourcePoses | None,
               ranges: Mapping[str, tuple[float, float]] | None = None,
               shear_spans: Mapping[str, tuple[float, float]] | None = None) -> TapTarget:
    """Tap ``tap_index``'s target: drawn (:func:`draw_target`) or, with ``source``, that tap of the source's
    (``ranges``, ``shear_spans``: parsed once by the caller, as :func:`draw_target`'s)."""
    shear_spans = shear_ranges(cfg) if shear_spans is None else shear_spans
    if source is None:
        return draw_target(cfg, tap_index, ranges, shear_spans)
    return target_from_values(source.row(tap_index), list(shear_spans))


def spanned_config(cfg: DictConfig, source: SourcePoses) -> DictConfig:
    """``cfg`` with the task's ranges and shear replaced by the span of the source's taps (for the reach check)."""
    span = {name: [float(np.min(v)), float(np.max(v))] for name, v in source.values.items()}
    task = {"ranges": {name: span[name] for name in POSE_COMPONENTS},
            "shear": {name: span[name] for name in shear_ranges(cfg)} or None}
    return OmegaConf.merge(cfg, {"task": task})


def tap_poses(rig: Rig, index: int, target: TapTarget) -> tuple[Pose, Pose | None]:
    """The contact pose of ``target`` at contour point ``index`` (z left to the tap) and its shear as a
    work-frame offset (None without one): x along the outward normal, y along the edge. The labels
    become the sim's motion here, through touchlab.convention."""
    contour = rig.object.contour
    contact = contour.edge_pose(index, target.r - rig.object.tap_inset, target.theta, 0.0, *target.sensor_tilt())
    normal, tangent = contour.normals[index], contour.tangents[index]
    along = sim_along_edge(target.y)
    if along:
        contact = contact.moved(x=contact.x + along * tangent[0], y=contact.y + along * tangent[1])
    if not target.shear:
        return contact, None
    s = sim_shear_offset({name: target.shear.get(name, 0.0) for name in SHEAR_COMPONENTS})
    planar = (s["shear_x"] * normal + s["shear_y"] * tangent) * MM
    return contact, Pose(float(planar[0]), float(planar[1]), s["shear_z"] * MM, math.radians(s["shear_Rx"]),
                         math.radians(s["shear_Ry"]), math.radians(s["shear_Rz"]))


def tap_labels(target: TapTarget, depth_mm: float, index: int, name: str, columns: Mapping[str, Any]) -> dict[str, Any]:
    """One tap's label row in the dataset's columns (mm / deg)."""
    labels = {"r_mm": target.r * 1e3, "theta_deg": math.degrees(target.theta),
              "roll_deg": math.degrees(target.roll), "pitch_deg": math.degrees(target.pitch),
              "depth_mm": depth_mm, "contour_index": index, "object": name, **target.shear}
    if "pose_y" in columns:
        labels["pose_y"] = target.y * 1e3
    return labels


def preprocessing(cfg: DictConfig):
    """``preprocess`` as a function of one frame (a real TacTip's chain: crop, adaptive threshold at the
    source resolution, circular mask, resize), or None when it is off."""
    spec = cfg.get("preprocess")
    if spec is None:
        return None
    known = {"crop", "threshold", "circle_mask_radius", "size"}
    if not isinstance(spec, (Mapping, DictConfig)) or set(spec) - known or "size" not in spec:
        raise TouchlabError(f"preprocess={spec!r} must map size: [height, width] and optionally crop: "
                            "[x, y, width, height], threshold: [block, offset], circle_mask_radius: pixels")
    crop, threshold = spec.get("crop"), spec.get("threshold")
    for key, value, length in (("crop", crop, 4), ("threshold", threshold, 2)):
        if value is not None and (isinstance(value, (str, bytes)) or not hasattr(value, "__len__")
                                  or len(value) != length):
            raise TouchlabError(f"preprocess.{key}={value!r} must be a list of {length} numbers "
                                f"({'[x, y, width, height]' if length == 4 else '[block, offset]'})")
    if crop is None and cfg.sensor.get("image_size") is None:
        raise TouchlabError(f"preprocess needs a crop: sensor={cfg.sensor.name} has no image_size")
    radius = spec.get("circle_mask_radius")
    if radius is not None:
        radius = check_number("preprocess.circle_mask_radius", radius, 0, open_lo=True)
    block, offset = threshold or (0, -5.0)
    try:
        size = Preprocess.from_config(spec["size"]).size
        # threshold and mask at the cropped source resolution, then resize (work_size None)
        return Preprocess(size, None if crop is None else tuple(int(c) for c in crop), int(block), float(offset),
                          "gaussian", int(round(radius or 0)), None)
    except TouchlabError:
        raise
    except (TypeError, ValueError):
        raise TouchlabError(f"preprocess={spec!r}: size, crop and threshold must hold numbers") from None


def randomization_ranges(cfg: DictConfig) -> dict[str, tuple[float, float]]:
    """``sensor_randomization`` as {key: (low, high)}: numeric sensor keys, checked against the sensor's config,
    and the preprocessing's ``preprocess.threshold_offset`` (when ``preprocess`` thresholds)."""
    spec = cfg.get("sensor_randomization") or {}
    if not isinstance(spec, (dict, DictConfig)):
        raise TouchlabError(f"sensor_randomization={spec!r} must map sensor keys to [low, high], "
                            "e.g. sensor_randomization={membrane_sigma_mm:[1.4,2.2]}")
    ranges = {}
    for key, bounds in spec.items():
        if key in PREPROCESS_RANDOMIZED:
            if not (cfg.get("preprocess") or {}).get("threshold"):
                raise TouchlabError(f"sensor_randomization.{key} varies the adaptive threshold's offset, but "
                                    "preprocess has no threshold; set preprocess.threshold: [block, offset]")
        elif key not in cfg.sensor or key.startswith("_"):
            raise TouchlabError(f"sensor_randomization.{key}: not a key of sensor={cfg.sensor.name}; the keys it "
                                f"can vary are: {', '.join(randomizable_keys(cfg))}")
        else:
            current = cfg.sensor[key]
            if isinstance(current, bool) or not isinstance(current, (int, float)):
                raise TouchlabError(f"sensor_randomization.{key}: sensor.{key}={current!r} is not a number to vary")
        lo, hi = check_range(f"sensor_randomization.{key}", bounds)
        ranges[str(key)] = (lo, hi)
    return ranges


def randomizable_keys(cfg: DictConfig) -> list[str]:
    """The keys ``sensor_randomization`` accepts for this config: the sensor's numeric keys, then the
    preprocessing's (those need ``preprocess.threshold``)."""
    numeric = [str(key) for key, value in cfg.sensor.items() if not str(key).startswith("_")
               and isinstance(value, (int, float)) and not isinstance(value, bool)]
    return numeric + list(PREPROCESS_RANDOMIZED)


def draw_sensor(cfg: DictConfig, ranges: dict[str, tuple[float, float]], tap_index: int) -> dict[str, float]:
    """The sensor constants of tap ``tap_index`` (uniform in each range), reproducible from (seed, index)."""
    rng = np.random.default_rng([int(cfg.seed), tap_index, 1])  # a stream apart from the tap's pose
    return {key: float(rng.uniform(lo, hi)) for key, (lo, hi) in ranges.items()}


def randomization_columns(ranges: Mapping[str, tuple[float, float]]) -> dict[str, Any]:
    """The dataset's per-tap columns of the drawn values: ``rand_<key>`` (dots as underscores), one per range."""
    return {RANDOMIZED_PREFIX + key.replace(".", "_"): np.float64 for key in ranges}


def randomization_labels(drawn: Mapping[str, float]) -> dict[str, float]:
    """One tap's drawn values under their ``randomization_columns`` names."""
    return {RANDOMIZED_PREFIX + key.replace(".", "_"): value for key, value in drawn.items()}


def randomized_sensor(cfg: DictConfig, rig: Rig, drawn: Mapping[str, float], tap_seed: int) -> SensorBackend:
    """The sensor of one tap: the rig's own when no sensor key is drawn, else one built with the drawn
    constants and ``seed`` = the tap's seed (so e.g. ``pin_jitter_mm`` draws this tap's own pin offsets)."""
    keys = {key: value for key, value in drawn.items() if key not in PREPROCESS_RANDOMIZED}
    if not keys:
        return rig.sensor
    seed = {"seed": tap_seed} if "seed" in cfg.sensor else {}
    return rig.build_sensor(OmegaConf.merge(cfg.sensor, keys, seed))


def randomized_preprocessing(process: Preprocess | None, drawn: Mapping[str, float]) -> Preprocess | None:
    """One tap's preprocessing: ``process`` with the drawn ``preprocess.threshold_offset``, if one is drawn."""
    if process is None or "preprocess.threshold_offset" not in drawn:
        return process
    return dataclasses.replace(process, threshold_offset=drawn["preprocess.threshold_offset"])


def sensor_yaml(sensor: DictConfig, ranges: dict[str, tuple[float, float]], batched: bool = False) -> str:
    """The sensor config stored with a dataset, its randomised keys' ranges under ``randomized`` and, for the
    batched renderer, ``renderer: batched`` (its pixels are not the one-image path's: a resume may not mix them)."""
    container = OmegaConf.to_container(sensor, resolve=True)
    if ranges:
        container["randomized"] = {key: list(bounds) for key, bounds in ranges.items()}
    if batched:
        container["renderer"] = "batched"
    return OmegaConf.to_yaml(container)


def dataset_path(cfg: DictConfig) -> Path:
    """The dataset file this collection writes (``path`` or ``<datasets_dir>/<dataset>.h5``)."""
    if cfg.get("path"):
        return Path(str(cfg.path)).expanduser().resolve()
    return Path(str(cfg.datasets_dir)) / f"{cfg.dataset}.h5"


def check_reachable(cfg: DictConfig, rig: Rig) -> None:
    """Refuse, before any tap, ranges whose deepest or most tilted tap the robot or sensor cannot make."""
    ranges, shear = collection_ranges(cfg), shear_ranges(cfg)

    def reach(pose: str, offset: str) -> float:
        lo, hi = ranges[pose]
        s_lo, s_hi = shear.get(offset, (0.0, 0.0))
        return max(abs(lo), abs(hi)) + max(abs(s_lo), abs(s_hi))

    # the press is at the read pose minus the shear: a rising slide (shear_z > 0) presses deeper first
    deepest = ranges["pose_z"][1] + max(shear.get("shear_z", (0.0, 0.0))[1], 0.0)
    try:
        rig.robot.check(Pose(z=rig.robot.surface_z - deepest * MM))
    except TouchlabError as exc:
        raise TouchlabError(f"task={cfg.task.name}: the deepest press ({deepest:g} mm) is refused: {exc}") from None
    jitter = rig.sensor.tilt_jitter  # a sensor that caps the tilt it represents refuses more in check_tilt
    rig.sensor.check_tilt(math.radians(reach("pose_Rx", "shear_Rx")) + jitter,
                          math.radians(reach("pose_Ry", "shear_Ry")) + jitter)


def run(cfg: DictConfig) -> Path:
    check_config("collect", cfg)
    kept_frames(cfg), randomization_ranges(cfg), preprocessing(cfg)  # each parsed once: a bad value stops here
    source = paired_source(cfg)
    total = planned_taps(cfg, source)
    path = dataset_path(cfg)
    check_existing(cfg, path, total, source)
    with tracked_run(cfg, "collect", run_name=f"collect-{cfg.dataset}") as mlrun, build_rig(cfg) as rig:
        motion = build_kind("motion", cfg.motion)
        if source is None:
            check_reachable(cfg, rig)
        else:
            try:
                check_reachable(spanned_config(cfg, source), rig)
            except TouchlabError as exc:
                raise TouchlabError(f"poses_from={source.path}: its taps cannot all be made here: {exc}") from None
        tapper = Tapper.build(cfg, rig, motion, source)
        tapper.use_batch(collect_batch(cfg))  # refused here, before a file is written, where it cannot render
        ranges, process, columns, index = tapper.ranges, tapper.process, tapper.columns, tapper.index
        contour = rig.object.contour
        lifted = contour.edge_pose(index, -rig.object.tap_inset, 0.0, rig.robot.surface_z + 0.01)
        rig.robot.move_to(lifted)
        rig.sensor.reset(seed=int(cfg.seed))
        reference = rig.sensor.read()
        stored = cfg if source is None else OmegaConf.merge(cfg, {"poses_from": str(source.path)})
        attrs = {
            "reference_image": reference if process is None else process(reference),
            "config": OmegaConf.to_yaml(stored, resolve=True),
            # the ranges count as part of the sensor: resuming with others would mix two sensors
            "sensor": sensor_yaml(cfg.sensor, ranges, batched=tapper.batched is not None),
            "seed": int(cfg.seed),
            "object": rig.object.name,
            "contour_index": index,
            "task": str(cfg.task.name),
        }
        image_shape = rig.sensor.frame_shape if process is None else attrs["reference_image"].shape
        frames_kept = tapper.frames_kept
        writer = DatasetWriter(path, image_shape, frames_kept, total, attrs, label_columns=columns,
                               overwrite=bool(cfg.overwrite))
        workers = collect_workers(cfg)
        with writer:
            start = writer.n_complete
            if start:
                print(f"[touchlab collect] resuming {path} at tap {start}/{total}")
            print(f"[touchlab collect] {tapper.describe()}, {workers} worker process{'es' if workers > 1 else ''}")
            began = time.perf_counter()
            with tqdm(desc="collect", unit="tap", initial=start, total=total) as bar:
                for block, chunks in tapped(cfg, tapper, start, total, workers):
                    images = None if chunks is not None else np.stack([kept for kept, _ in block])
                    writer.write_taps(images, [labels for _, labels in block], chunks)
                    bar.update(len(block))
            elapsed = time.perf_counter() - began
            done = total - start
        rate = done / elapsed if elapsed > 0 else float("nan")
        _log_results(cfg, path, mlrun, done, rate)
    paired = "" if source is None else f" at the labelled poses of {source.path}"
    print(f"[touchlab collect] {done} taps{paired} in {elapsed:.1f} s ({rate:.1f} taps/s) -> {path}")
    print(f"[touchlab collect] run dir: {run_dir()}")
    return path


def record_tap(rig: Rig, motion: Motion, sensor: SensorBackend, index: int, target: TapTarget, keep: str,
               frames_kept: int, process: Preprocess | None) -> tuple[np.ndarray, float]:
    """One tap of ``motion`` at ``target`` (contour point ``index``): its ``frames_kept`` kept frames
    (``keep``: around the peak, or the frame read at the labelled pose), through ``process`` when given,
    and the depth (m below the top) of the frame they are centred on. The sensor is not reset here."""
    contact, shear = tap_poses(rig, index, target)
    result = motion.record(rig.robot, sensor, contact, depth=target.depth, shear=shear)
    if keep == "peak":
        kept, centre = peak_frames(result.frames, frames_kept, return_peak=True)
    else:
        centre = result.read_index
        kept = result.frames[peak_window(centre, frames_kept, len(result.frames))]
    if process is not None:
        kept = np.stack([process(frame) for frame in kept])
    return kept, rig.robot.surface_z - result.poses[centre].z


@dataclass
class Tapper:
    """Collection's taps by index: each one's kept frames and label row, the same wherever and with whom it is
    recorded (its pose, sensor and noise come from (seed, index) alone). One by one through the rig's sensor
    (today's path), or, after :meth:`use_batch`, ``batch`` taps at a time through the batched renderer."""

    cfg: DictConfig
    rig: Rig
    motion: Motion
    source: SourcePoses | None
    ranges: dict[str, tuple[float, float]]
    process: Preprocess | None
    columns: dict[str, Any]
    index: int
    keep: str
    frames_kept: int
    batched: BatchedTaps | None = None
    spans: tuple[dict[str, tuple[float, float]], dict[str, tuple[float, float]]] | None = None  # pose, shear ranges

    def target(self, k: int) -> TapTarget:
        """Tap ``k``'s target, the config's ranges parsed once (4 ms a tap otherwise)."""
        if self.spans is None:
            self.spans = collection_ranges(self.cfg), shear_ranges(self.cfg)
        return tap_target(self.cfg, k, self.source, *self.spans)

    @classmethod
    def build(cls, cfg: DictConfig, rig: Rig, motion: Motion, source: SourcePoses | None) -> Tapper:
        """The tapper of ``cfg`` on ``rig``: its randomisation, preprocessing, columns and contour point."""
        ranges = randomization_ranges(cfg)
        keep, frames_kept = kept_frames(cfg)
        index = rig.object.contour.index_facing(math.radians(float(cfg.contour_angle_deg)))
        return cls(cfg, rig, motion, source, ranges, preprocessing(cfg),
                   {**label_columns_for(cfg), **randomization_columns(ranges)}, index, keep, frames_kept)

    def use_batch(self, size: int | None) -> None:
        """Record ``size`` taps per call through the batched renderer (None: one by one); refused, with the
        reason and its fix, where the configuration is not one the batch renders."""
        if size is None:
            return
        sensor_keys = [key for key in self.ranges if key not in PREPROCESS_RANDOMIZED]
        reason = batch_refusal(self.cfg, self.rig, self.motion, sensor_keys)
        if reason is not None:
            raise TouchlabError(f"batch={size}: {reason}; or set batch=null (one image at a time)")
        self.batched = BatchedTaps(self.rig, self.motion, size, self.keep, self.frames_kept)

    def describe(self) -> str:
        """How the taps are rendered, for the job's printout."""
        if self.batched is None:
            return "one image at a time (batch=null)"
        return f"batched renderer, {self.batched.size} taps per call (batch={self.batched.size})"

    def taps(self, indices: Sequence[int]) -> list[tuple[np.ndarray, dict[str, Any]]]:
        """The taps ``indices``: each one's kept frames and label row, in order."""
        if self.batched is None:
            return [self._tap(k) for k in indices]
        out = []
        for first in range(0, len(indices), self.batched.size):
            out += self._batch(list(indices[first:first + self.batched.size]))
        return out

    def _tap(self, k: int) -> tuple[np.ndarray, dict[str, Any]]:
        """Tap ``k`` through the rig's sensor (or its own randomised one), as collect has always recorded it."""
        cfg, rig = self.cfg, self.rig
        target = self.target(k)
        tap_seed = int(cfg.seed) * TAP_SEED_STRIDE + k
        drawn = draw_sensor(cfg, self.ranges, k) if self.ranges else {}  # domain randomisation: this tap's own
        sensor = randomized_sensor(cfg, rig, drawn, tap_seed)  # sensor constants and preprocessing
        tap_process = randomized_preprocessing(self.process, drawn)
        sensor.reset(seed=tap_seed)
        kept, depth = record_tap(rig, self.motion, sensor, self.index, target, self.keep, self.frames_kept, tap_process)
        if sensor is not rig.sensor:
            sensor.close()
        return kept, {**tap_labels(target, depth * 1e3, self.index, rig.object.name, self.columns),
                      **randomization_labels(drawn)}

    def _batch(self, indices: list[int]) -> list[tuple[np.ndarray, dict[str, Any]]]:
        """Taps ``indices`` (at most the batch's size) recorded together; seeds and draws as :meth:`_tap`'s."""
        cfg, rig = self.cfg, self.rig
        targets = [self.target(k) for k in indices]
        drawn = [draw_sensor(cfg, self.ranges, k) if self.ranges else {} for k in indices]
        taps = [(*tap_poses(rig, self.index, target), target.depth) for target in targets]
        recorded = self.batched.record(taps, [int(cfg.seed) * TAP_SEED_STRIDE + k for k in indices],
                                       [randomized_preprocessing(self.process, d) for d in drawn])
        return [(kept, {**tap_labels(target, depth * 1e3, self.index, rig.object.name, self.columns),
                        **randomization_labels(d)}) for (kept, depth), target, d in zip(recorded, targets, drawn)]


def collect_batch(cfg: DictConfig) -> int | None:
    """``batch``: taps rendered per call by the batched renderer, or None (today's one-image path)."""
    value = cfg.get("batch")
    return None if value is None else int(check_number("batch", value, 1, integer=True))


def collect_workers(cfg: DictConfig) -> int:
    """``workers``: processes recording blocks of taps (1: this process alone)."""
    return int(check_number("workers", cfg.get("workers", 1), 1, integer=True))


def tap_blocks(start: int, total: int, size: int) -> list[range]:
    """Taps ``start`` to ``total`` in blocks whose edges are multiples of ``size`` (the first may be short), so a
    resumed or parallel collection groups the taps into batches as an uninterrupted serial one does."""
    edges = [start, *range((start // size + 1) * size, total, size), total]
    return [range(lo, hi) for lo, hi in zip(edges, edges[1:]) if hi > lo]


def tapped(cfg: DictConfig, tapper: Tapper, start: int, total: int, workers: int):
    """Taps ``start`` to ``total`` in tap order, block by block: (a list of (kept frames, label row), None), or from
    a worker (a list of (None, label row), the taps' deflated images). Recorded here or by ``workers`` processes,
    each recording whole blocks while this one takes them in order as they come back. A block is a batch; on the
    one-image path one tap here (written as today), SERIAL_BLOCK in workers."""
    if tapper.batched is not None:
        size = tapper.batched.size
    else:
        size = SERIAL_BLOCK if workers > 1 else 1
    blocks = tap_blocks(start, total, size)
    if workers <= 1 or len(blocks) <= 1:
        for block in blocks:
            yield tapper.taps(block), None
        return
    import multiprocessing

    batch = None if tapper.batched is None else tapper.batched.size
    context = multiprocessing.get_context("fork")  # the workers start from this process's parsed config
    # a batched tapper touches no MuJoCo state (its poses are worked out), so forked workers take a copy of this
    # one, warm, instead of building their own; the one-image path's workers build their own rig
    _WORKER[:] = [tapper] if tapper.batched is not None else []
    # OpenCV on one thread in the workers, as they share the cores; set before the fork, as a forked child that
    # touches the thread pool it inherited (cv2.setNumThreads there) waits on threads it does not have
    threads = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        yield from _pooled(blocks, workers, context, cfg, batch)
    finally:
        cv2.setNumThreads(threads)
        _WORKER.clear()


def _pooled(blocks: list[range], workers: int, context: Any, cfg: DictConfig, batch: int | None):
    """``blocks`` recorded by ``workers`` forked processes, in order, at most two blocks per worker in flight."""
    from collections import deque
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(min(workers, len(blocks)), mp_context=context, initializer=_start_worker,
                             initargs=(cfg, batch)) as pool:
        pending: deque = deque()
        queued = iter(blocks)
        for block in queued:
            pending.append(pool.submit(_worker_taps, block.start, block.stop))
            if len(pending) >= 2 * workers:
                break
        while pending:
            results = pending.popleft().result()
            for block in queued:
                pending.append(pool.submit(_worker_taps, block.start, block.stop))
                break
            yield results


_WORKER: list[Tapper] = []  # a worker process's tapper, built once by _start_worker


def _start_worker(cfg: DictConfig, batch: int | None) -> None:
    """A collect worker: the forked copy of the parent's batched tapper, else its own rig and tapper of ``cfg``
    (closed when the process ends)."""
    import atexit

    if _WORKER:
        return
    rig = build_rig(cfg)
    atexit.register(rig.close)
    tapper = Tapper.build(cfg, rig, build_kind("motion", cfg.motion), paired_source(cfg))
    tapper.use_batch(batch)
    _WORKER.append(tapper)


def _worker_taps(start: int, stop: int) -> tuple[list[tuple[None, dict[str, Any]]], list[bytes]]:
    """Taps ``start`` to ``stop`` recorded by this worker's tapper: each one's label row and its images deflated
    for the writer (the images themselves stay here: a quarter of the bytes to send)."""
    taps = _WORKER[0].taps(range(start, stop))
    return [(None, labels) for _, labels in taps], [compress_tap(kept) for kept, _ in taps]


def paired_source(cfg: DictConfig) -> SourcePoses | None:
    """The ``poses_from`` dataset's poses (None without it); the keys that draw ranges are refused beside it."""
    if not cfg.get("poses_from"):
        return None
    drawn = [key for key in (*RANGE_OVERRIDES, "tilt_jitter_deg") if cfg.get(key) is not None]
    if drawn:
        raise TouchlabError(f"{drawn[0]}={cfg[drawn[0]]!r} sets a range to draw from, but poses_from="
                            f"{cfg.poses_from} gives every tap's pose; unset {drawn[0]} (null) or poses_from")
    return source_poses(cfg, cfg.poses_from)


def planned_taps(cfg: DictConfig, source: SourcePoses | None) -> int:
    """How many taps to collect: ``taps``, else every tap of the ``poses_from`` source, else DEFAULT_TAPS;
    refused beyond the source's taps (tap i takes the source's tap i)."""
    if cfg.get("taps") is None:
        return DEFAULT_TAPS if source is None else len(source)
    taps = int(cfg.taps)
    if source is not None and taps > len(source):
        raise TouchlabError(f"taps={taps}, but poses_from={source.path} holds {len(source)} taps; pass "
                            f"taps={len(source)} or fewer (or taps=null for all of them)")
    return taps


def check_existing(cfg: DictConfig, path: Path, taps: int, source: SourcePoses | None = None) -> None:
    """Refuse, before anything runs, a dataset already at ``path`` that this collection would not give as
    asked: one not to be resumed, one holding more than ``taps`` taps, or one paired with another
    ``poses_from`` dataset than ``source`` (``overwrite`` replaces any)."""
    if not path.exists() or cfg.overwrite:
        return
    if not cfg.resume:
        raise TouchlabError(f"dataset {path} exists; pass resume=true to continue it, "
                            "overwrite=true to replace it, or choose another dataset=NAME")
    paired = stored_poses_from(path)
    wanted = None if source is None else str(source.path)
    if paired != wanted:
        raise TouchlabError(f"dataset {path} was collected with poses_from={paired}, not {wanted}, so resuming "
                            "would mix two sets of poses; pass the same poses_from, overwrite=true to replace it, "
                            "or choose another dataset=NAME")
    held = complete_taps(path)
    if held > taps:
        raise TouchlabError(f"dataset {path} already holds {held} taps, more than taps={taps}; pass "
                            f"taps={held} to keep it as it is, overwrite=true to collect {taps} anew, "
                            "or choose another dataset=NAME")


def stored_poses_from(path: Path) -> str | None:
    """The ``poses_from`` a dataset file was collected with (its config attribute), None for a drawn one."""
    stored = OmegaConf.create(str(file_attrs(path).get("config") or "{}"))
    return stored.get("poses_from") or None


def kept_frames(cfg: DictConfig) -> tuple[str, int]:
    """(``keep``, ``frames_kept``) with nulls resolved: the paper's 7 frames around the peak for a task
    at one depth without shear; else the one frame read at the labelled pose, as the depth (and a
    shear) changes from frame to frame while the label holds one value."""
    ranges = collection_ranges(cfg)
    one_pose = ranges["pose_z"][0] == ranges["pose_z"][1] and not shear_ranges(cfg)
    keep = cfg.get("keep") or ("peak" if one_pose else "read")
    if keep not in KEEP:
        raise TouchlabError(f"keep={keep!r} must be one of: {', '.join(KEEP)} (or null)")
    frames = cfg.get("frames_kept")
    if frames is None:
        return keep, PAPER_FRAMES_KEPT if one_pose else 1
    return keep, int(check_number("frames_kept", frames, 1, integer=True))


def _log_results(cfg: DictConfig, path: Path, mlrun: object, done: int, rate: float) -> None:
    from touchlab.plots import dataset_preview

    with open_dataset(path) as data:
        fig = dataset_preview(data, int(cfg.preview_taps), task=task_of(cfg.get("task")))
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
