"""One typed schema per job: dataclasses in Hydra's ConfigStore, and the one checker of their ranges.

Each job's YAML lists its schema first in its defaults (``- schema_train``), so Hydra composes the
job's config onto typed nodes: a key the job does not have, or a value of the wrong type, fails at
composition. Ranges, choices and rules OmegaConf cannot express sit in each field's metadata
(:func:`number`, :func:`integer`, :func:`one_of`, :func:`rule`) and :func:`check_config` checks them
all, before any work. Plugin sections (``model``, ``sensor``, ``robot``, …) are open here: their keys
are their plugin's, checked by its class.

The rules read the config folders (:mod:`touchlab.config_dirs`), the installed options
(:mod:`touchlab.plugins`) and tasks; this module imports neither :mod:`touchlab.config`, which composes
on top of it, nor a job.

The YAML gives every value (a field here defaults to MISSING unless it is optional in the YAML, as
``preset.policies``). A mapping that may be null is typed ``Any``: OmegaConf 2.3 cannot merge a mapping
into a null ``Optional[Dict]``. A new key: a field in its job's dataclass below (with its range if it is
a number), then its line in the YAML.
"""
from __future__ import annotations

import dataclasses
import functools
import typing
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Optional

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, ListConfig, OmegaConf
from omegaconf.errors import InterpolationResolutionError

from touchlab.config_dirs import conf_dirs, experiments_matching
from touchlab.errors import TouchlabError
from touchlab.parallel import resolve_jobs
from touchlab.plugins import available_options
from touchlab.task import task_of
from touchlab.validate import check_number, check_range

Rule = Callable[[str, Any, DictConfig], None]  # (dotted key, value, the whole config): raises TouchlabError
SHOW_MODES = ("object", "tap")
IMPORT_PREPROCESS_KEYS = ("bbox", "thresh", "circle_mask_radius")


@dataclass(frozen=True)
class Range:
    """Allowed numbers: ``[lo, hi]`` (either end open or absent); a bound may name another key
    (``"max_offset_mm"``, ``"-max_offset_mm"``). A list value has each item checked; null passes
    where the field is Optional."""

    lo: float | str | None = None
    hi: float | str | None = None
    integer: bool = False
    open_lo: bool = False
    open_hi: bool = False

    def __call__(self, key: str, value: Any, cfg: DictConfig) -> None:
        if value is None:
            return
        lo, hi = _bound(self.lo, cfg), _bound(self.hi, cfg)
        items = value if isinstance(value, (list, tuple, ListConfig)) else [value]
        for item in items:
            check_number(key, item, lo, hi, integer=self.integer, open_lo=self.open_lo, open_hi=self.open_hi)


def _bound(bound: float | str | None, cfg: DictConfig) -> float | None:
    if not isinstance(bound, str):
        return bound
    sign = -1.0 if bound.startswith("-") else 1.0
    return sign * float(OmegaConf.select(cfg, bound.lstrip("-")))


def _default(default: Any) -> dict[str, Any]:
    """A field's default: MISSING (the job's YAML gives every value), else ``default`` (copied if a list)."""
    if isinstance(default, (list, dict)):
        return {"default_factory": lambda: type(default)(default)}
    return {"default": default}


def number(lo: float | str | None = None, hi: float | str | None = None, *, open_lo: bool = False,
           open_hi: bool = False, default: Any = MISSING) -> Any:
    """A field of finite numbers (a number or a list of them) in ``[lo, hi]``."""
    return field(**_default(default), metadata={"check": Range(lo, hi, False, open_lo, open_hi)})


def integer(lo: float | None = None, hi: float | None = None, *, default: Any = MISSING) -> Any:
    """A field of integers (an integer or a list of them) in ``[lo, hi]``."""
    return field(**_default(default), metadata={"check": Range(lo, hi, True)})


def one_of(options: tuple[str, ...], *, default: Any = MISSING) -> Any:
    """A field whose value (or each value of a list) is one of ``options``."""
    def check(key: str, value: Any, cfg: DictConfig) -> None:
        for item in value if isinstance(value, ListConfig) else [value]:
            if item not in options:
                raise TouchlabError(f"{key}={item!r}: must be one of {', '.join(options)}")
    return field(**_default(default), metadata={"check": check})


def rule(check: Rule, *, default: Any = MISSING) -> Any:
    """A field checked by ``check(key, value, cfg)``: what depends on other keys or on the installed options."""
    return field(**_default(default), metadata={"check": check})


def _options_of(group: str) -> Rule:
    """A non-empty list of options of a config group (``preset.models``: options of ``model``)."""
    def check(key: str, value: Any, cfg: DictConfig) -> None:
        options = available_options(group)
        if not value or any(str(v) not in options for v in value):
            raise TouchlabError(f"{key}={list(value)}: must list options of {group} from: {', '.join(options)}")
    return check


def _non_empty(example: str) -> Rule:
    def check(key: str, value: Any, cfg: DictConfig) -> None:
        if not value or (isinstance(value, str) and not value.strip()):
            raise TouchlabError(f"{key}={_text(value)}: must not be empty, e.g. {key}={example}")
    return check


def _device(key: str, value: Any, cfg: DictConfig) -> None:
    """auto, cpu, cuda or cuda:N (cuda only where torch sees a GPU): touchlab.device.resolve_device."""
    from touchlab.device import resolve_device  # imports torch: only a job with a device key pays for it

    resolve_device(value)


def _precision(key: str, value: Any, cfg: DictConfig) -> None:
    """32, bf16-mixed or 16-mixed: touchlab.device.check_precision."""
    from touchlab.device import check_precision  # imports torch, as above

    check_precision(value)


def _parallel_jobs(key: str, value: Any, cfg: DictConfig) -> None:
    """auto (one per core) or a whole number ≥ 1: touchlab.parallel.resolve_jobs."""
    resolve_jobs(value, 1)


def _text(value: Any) -> str:
    return repr(list(value)) if isinstance(value, ListConfig) else repr(value)


# ------------------------------------------------------------------ shared by every job (conf/base.yaml)
@dataclass
class Paths:
    outputs: str = MISSING


@dataclass
class Tracking:
    uri: str = MISSING
    experiment: str = MISSING
    enabled: bool = MISSING


@dataclass
class Base:
    paths: Paths = field(default_factory=Paths)
    tracking: Tracking = field(default_factory=Tracking)
    seed: int = integer(0)


def plugin(check: Rule | None = None) -> Any:
    """A plugin group's section (``model``, ``sensor``, …): open here, its keys are its class's."""
    return field(default=None, metadata={"plugin": True, **({"check": check} if check else {})})


def plugin_sections(job: str) -> list[str]:
    """The job's plugin sections, whose keys the schema leaves open."""
    return [spec.name for spec in dataclasses.fields(SCHEMAS[job]) if spec.metadata.get("plugin")]


@dataclass
class Rig(Base):
    """A job on a rig: the object, the robot and the sensor."""

    object: Any = plugin()
    robot: Any = plugin()
    sensor: Any = plugin()


# ------------------------------------------------------------------ train
@dataclass
class Train(Base):
    model: Any = plugin()
    task: Any = plugin()
    dataset: str = MISSING
    datasets_dir: str = MISSING
    path: Optional[str] = MISSING
    val_fraction: float = number(0, 1, open_lo=True, open_hi=True)
    max_epochs: int = integer(1)
    patience: int = integer(1)
    batch_size: int = integer(1)
    lr: float = number(0, open_lo=True)
    decay: float = number(0)
    lr_schedule: str = MISSING  # checked by touchlab.training.Trainer against its LR_SCHEDULES
    train_fraction: float = number(0, 1, open_lo=True)
    init_from: Optional[str] = MISSING
    shift_augmentation: Optional[float] = number(0, 0.5, open_hi=True)
    ema_decay: Optional[float] = number(0, 1, open_lo=True, open_hi=True)
    accelerator: str = MISSING
    threads: Optional[int] = integer(1)
    deterministic: bool = MISSING
    log_mlflow_model: bool = MISSING
    resume: bool = MISSING
    checkpoint_dir: str = MISSING
    precision: Any = rule(_precision)


# ------------------------------------------------------------------ collect
def _min_max(lo: float, hi: float) -> Rule:
    """null, or a [min, max] pair within [lo, hi] with min ≤ max."""
    def check(key: str, value: Any, cfg: DictConfig) -> None:
        if value is not None:
            check_range(key, value, lo, hi)
    return check


@dataclass
class Collect(Rig):
    motion: Any = plugin()
    task: Any = plugin()
    dataset: str = MISSING
    datasets_dir: str = MISSING
    path: Optional[str] = MISSING
    taps: Optional[int] = integer(1)  # null: 2000, or every tap of poses_from (jobs.collect.planned_taps)
    frames_kept: Optional[int] = integer(1)
    keep: Optional[str] = MISSING  # checked with the task's depths by jobs.collect.kept_frames
    r_range_mm: Optional[List[float]] = rule(_min_max(-20.0, 20.0))  # jobs.collect.RANGE_OVERRIDES' limits
    theta_range_deg: Optional[List[float]] = rule(_min_max(-90.0, 90.0))
    tilt_jitter_deg: Optional[float] = number(0, 10)
    contour_angle_deg: float = number(-360, 360)
    resume: bool = MISSING
    overwrite: bool = MISSING
    preview_taps: int = integer(0)
    preprocess: Any = MISSING  # parsed by jobs.collect.preprocessing
    sensor_randomization: Any = MISSING  # parsed by jobs.collect.randomization_ranges
    poses_from: Optional[str] = MISSING  # read by jobs.collect.source_poses
    batch: Optional[int] = integer(1)  # null: one image at a time; B: B taps per call (jobs.collect_batch)
    workers: int = integer(1)  # processes recording blocks of taps, written in tap order (jobs.collect.tapped)


# ------------------------------------------------------------------ follow
def _policy_step(key: str, value: Any, cfg: DictConfig) -> None:
    """A policy's ``step_mm`` (the step along the edge every follow row varies) is positive."""
    if isinstance(value, DictConfig) and "step_mm" in value:
        check_number(f"{key}.step_mm", value.step_mm, 0, open_lo=True)


@dataclass
class Follow(Rig):
    motion: Any = plugin()
    policy: Any = plugin(_policy_step)
    perception: Any = plugin()
    model_path: Any = MISSING  # a path, a runs:/ URI or a list of them (their mean): the same for the two below
    model_path_tap: Any = MISSING
    model_path_slide: Any = MISSING
    threads: Optional[int] = integer(1)
    translator_path: Optional[str] = MISSING  # a translator.pt the model perception runs its frames through
    r_init_mm: float = number("-max_offset_mm", "max_offset_mm", open_lo=True, open_hi=True)
    depth_offset_mm: float = number(-10, 10)
    max_offset_mm: float = number(0, open_lo=True)
    max_steps: Optional[int] = integer(1)
    end_tolerance_mm: float = number(0, open_lo=True)
    video: bool = MISSING
    video_fps: float = number(0, open_lo=True)
    arrow_every: int = integer(1)
    label: Optional[str] = MISSING
    row: Any = MISSING
    paper: Any = MISSING
    device: str = rule(_device)
    precision: Any = rule(_precision)
    start_tilt_deg: List[float] = number(-40, 40)  # a 3-D follow starts tilted by (roll, pitch) from the surface
    max_lift_mm: float = number(0, open_lo=True)  # a 3-D follow fails this far out of contact


# ------------------------------------------------------------------ evaluate
@dataclass
class Evaluate(Base):
    task: Any = plugin()
    model_path: Any = MISSING  # a path, a runs:/ URI or a list of them (their mean)
    translator_path: Optional[str] = MISSING  # a translator.pt each image goes through before the model
    dataset: str = MISSING
    datasets_dir: str = MISSING
    path: Optional[str] = MISSING
    central_band_mm: float = number(0, open_lo=True)
    moving_average_points: int = integer(1)
    batch_size: int = integer(1)
    label: Optional[str] = MISSING
    device: str = rule(_device)
    precision: Any = rule(_precision)


# ------------------------------------------------------------------ adapt
@dataclass
class Adapt(Base):
    model_path: str = rule(_non_empty("outputs/runs/train/<run>/model.pt"))
    path: str = rule(_non_empty("outputs/datasets/real.h5"))
    taps: Optional[int] = integer(1)
    batch_size: int = integer(2)
    threads: Optional[int] = integer(1)


# ------------------------------------------------------------------ correct
@dataclass
class Correct(Base):
    model_path: Any = rule(_non_empty("outputs/runs/train/<run>/model.pt"))
    path: str = rule(_non_empty("outputs/datasets/real_labelled.h5"))
    taps: Optional[int] = integer(1)
    degrees: List[int] = integer(1, 4)
    folds: int = integer(2)
    ridge: float = number(0)
    seed: int = integer(0)
    threads: Optional[int] = integer(1)


# ------------------------------------------------------------------ translate
@dataclass
class Translate(Base):
    translator: Any = plugin()
    real: str = rule(_non_empty("outputs/datasets/real.h5"))
    sim: str = rule(_non_empty("outputs/datasets/real_sim.h5"))
    frame: int = integer(0)
    max_taps: int = integer(2)
    val_fraction: float = number(0, 1, open_lo=True, open_hi=True)
    epochs: int = integer(1)
    batch_size: int = integer(1)
    lr: float = number(0, open_lo=True)
    gradient_weight: float = number(0)
    shift_augmentation: float = number(0, 0.5, open_hi=True)
    accelerator: str = MISSING
    threads: Optional[int] = integer(1)
    examples: int = integer(1)


# ------------------------------------------------------------------ import
def _dataset_name(key: str, value: Any, cfg: DictConfig) -> None:
    _non_empty("mine")(key, value, cfg)
    if "/" in value:
        raise TouchlabError(f"{key}={value!r}: a dataset name, not a path (it is written to datasets_dir)")


def _image_dir(key: str, value: Any, cfg: DictConfig) -> None:
    if value is not None and not value.strip():
        raise TouchlabError(f"{key}={value!r}: must be null (find images/ or processed_images/) "
                            "or the name of the image folder")


def _pair(what: str) -> Rule:
    def check(key: str, value: Any, cfg: DictConfig) -> None:
        if len(value) != 2:
            raise TouchlabError(f"{key}={_text(value)}: must be {what}")
        Range(8, 4096, integer=True)(key, value, cfg)
    return check


def _import_preprocess(key: str, value: Any, cfg: DictConfig) -> None:
    """null (the dataset's own sensor_image_params.json), false (off) or a mapping of preprocessing keys."""
    if isinstance(value, DictConfig):
        unknown = sorted(set(value) - set(IMPORT_PREPROCESS_KEYS))
        if unknown:
            raise TouchlabError(f"{key}.{unknown[0]}: not a preprocessing key; use {', '.join(IMPORT_PREPROCESS_KEYS)}")
    elif value not in (None, False):
        raise TouchlabError(f"{key}={value!r}: must be null, false or a mapping of {', '.join(IMPORT_PREPROCESS_KEYS)}")


@dataclass
class Import(Base):
    task: Any = plugin()
    folder: str = MISSING
    dataset: str = rule(_dataset_name)
    datasets_dir: str = MISSING
    image_dir: Optional[str] = rule(_image_dir)
    image_column: str = rule(_non_empty("sensor_image"))
    image_size: List[int] = rule(_pair("[height, width] in pixels (8 to 4096 each)"))
    preprocess: Any = rule(_import_preprocess)
    object_name: str = MISSING


# ------------------------------------------------------------------ report
@dataclass
class Report(Base):
    experiments: List[str] = rule(_non_empty("[follow]"))
    parent_run: Optional[str] = MISSING
    job: Optional[str] = MISSING
    filter: Optional[str] = MISSING
    group_by: List[str] = MISSING
    metrics: List[str] = MISSING
    figure_artifact: Optional[str] = MISSING
    out: str = rule(_non_empty("outputs/reports/mine"))


# ------------------------------------------------------------------ show
@dataclass
class ShowTap:
    r_mm: float = number(-20, 20)
    theta_deg: float = number(-180, 180)
    contour_angle_deg: float = number(-360, 360)


@dataclass
class Show(Rig):
    what: str = one_of(SHOW_MODES)
    normals_every_mm: float = number(0, open_lo=True)
    render_size_px: int = integer(16, 4096)
    tap: ShowTap = field(default_factory=ShowTap)


# ------------------------------------------------------------------ reproduce
def _follows_only(cfg: DictConfig) -> bool:
    """A preset that names a ``perception`` follows with it and trains nothing (``preset=surface``)."""
    return cfg.preset.get("perception") is not None


def _models_unless_perception(key: str, value: Any, cfg: DictConfig) -> None:
    """``preset.models``: options of ``model``, none needed when the preset follows with its own perception."""
    if not _follows_only(cfg) or value:
        _options_of("model")(key, value, cfg)


def _perception_option(key: str, value: Any, cfg: DictConfig) -> None:
    """``preset.perception``, when set, names a conf/perception option."""
    if value is not None and str(value) not in available_options("perception"):
        raise TouchlabError(f"{key}={value!r} must name a conf/perception option, one of: "
                            f"{', '.join(available_options('perception'))}")


def _member_of_models(key: str, value: Any, cfg: DictConfig) -> None:
    if value is None and _follows_only(cfg):
        return
    models = [str(m) for m in cfg.preset.models]
    if str(value) not in models:
        raise TouchlabError(f"{key}={value!r}: must be one of preset.models={models}")


def _follow_patterns(key: str, value: Any, cfg: DictConfig) -> None:
    if not experiments_matching(list(value)):
        raise TouchlabError(f"{key}={list(value)}: matches no config in "
                            f"{' or '.join(str(d / 'experiment') for d in conf_dirs())}")


def _task_file(key: str, name: Any) -> None:
    """``name`` (given as ``key``) names a conf/task option."""
    tasks = available_options("task")
    if str(name) not in tasks:
        raise TouchlabError(f"{key}={name!r} must name a conf/task file, one of: {', '.join(tasks)}")


def _follows_contours(key: str, value: Any, cfg: DictConfig) -> None:
    """reproduce's task must name its conf/task file and predict r and θ (its follows need them)."""
    _task_file("task.name", value.name)
    task = task_of(value)
    if not {"r_mm", "theta_deg"} <= set(task.keys):
        raise TouchlabError(f"reproduce follows contours, which needs r (mm) and theta (deg); {task.describe()} "
                            "has no such targets: use task=edge_2d (the paper's), edge_3d or edge_5d")


def _task_option(key: str, value: Any, cfg: DictConfig) -> None:
    """``preset.range_task``, when set, names a conf/task option."""
    if value is not None:
        _task_file(key, value)


@dataclass
class Preset:
    name: str = MISSING
    train_taps: int = integer(10, default=2000)  # (the defaults: a follow-only preset, ``perception`` set, needs none)
    test_taps: int = integer(1, default=2000)
    models: List[str] = rule(_models_unless_perception, default=[])
    train: Dict[str, Any] = field(default_factory=dict)  # overrides of every `touchlab train` step
    tap_model: Optional[str] = rule(_member_of_models, default=None)
    slide_model: Optional[str] = rule(_member_of_models, default=None)
    follow: List[str] = rule(_follow_patterns)
    policies: List[str] = rule(_options_of("policy"), default=["servo"])
    ensemble: int = integer(1, default=1)
    range_taps: Optional[int] = integer(1, default=None)  # null: train_taps
    range_collections: List[str] = field(default_factory=list)
    range_task: Optional[str] = rule(_task_option, default=None)  # null: the job's task
    range_with_train: bool = True  # the ranges' training set includes train.h5 (same frames_kept needed)
    stack_follow: List[str] = field(default_factory=list)  # overrides of every follow of a policy other than servo
    stack_slide: List[str] = field(default_factory=list)  # and of those of them that slide, after stack_follow
    perception: Optional[str] = rule(_perception_option, default=None)  # set: follow with it, collect and train nothing
    robots: List[str] = rule(_options_of("robot"), default=["sim"])  # a follow-only preset follows on each


@dataclass
class Reproduce(Base):
    preset: Preset = field(default_factory=Preset)
    task: Any = plugin(_follows_contours)
    workdir: str = MISSING
    overrides: List[str] = field(default_factory=list)
    follow_jobs: Any = rule(_parallel_jobs)
    device: str = rule(_device)
    precision: Any = rule(_precision)
    retrain: bool = MISSING
    deterministic: bool = MISSING


# ------------------------------------------------------------------ transfer
@dataclass
class Transfer(Base):
    task: Any = plugin()
    name: str = MISSING
    workdir: str = MISSING
    real_train: str = MISSING
    real_test: str = MISSING
    labelled_taps: int = integer(1, 200)
    sim_taps: int = integer(10)
    sim: List[str] = field(default_factory=list)
    sensors: List[Any] = field(default_factory=list)  # [{name, overrides: [collect overrides]}]
    levers: List[str] = field(default_factory=list)
    randomisation: Any = None    # {sensor key: [low, high]}
    train: List[str] = field(default_factory=list)
    sim_train: List[str] = field(default_factory=list)
    finetune_train: List[str] = field(default_factory=list)
    translate: List[str] = field(default_factory=list)
    adapt: List[str] = field(default_factory=list)
    correct: List[str] = field(default_factory=list)
    calibrate: List[str] = field(default_factory=list)
    reading_rounds: int = integer(1, 10)
    reference_model: Optional[str] = None
    overrides: List[str] = field(default_factory=list)
    device: str = rule(_device)
    precision: Any = rule(_precision)
    retrain: bool = MISSING
    deterministic: bool = MISSING


# ------------------------------------------------------------------ calibrate
CONTACT_RANGES = {"r_mm": (-15, 15), "theta_deg": (-90, 90), "depth_mm": (0.1, 5)}  # allowed per contact


def _fitted_keys(key: str, value: Any, cfg: DictConfig) -> None:
    """Every fitted key is a key of the sensor and has its [min, max] bounds, min < max."""
    if not value:
        raise TouchlabError(f"{key}=[]: name at least one sensor key to fit, e.g. {key}=[membrane_sigma_mm]")
    for name in value:
        if name not in cfg.sensor:
            raise TouchlabError(f"{key} lists {name!r}, which is not a key of sensor={cfg.sensor.name}; "
                                f"its keys: {', '.join(k for k in cfg.sensor if not k.startswith('_'))}")
        if name not in cfg.bounds:
            raise TouchlabError(f"{key} lists {name!r} but bounds.{name} is missing: add bounds.{name}=[min,max]")
        lo, hi = check_range(f"bounds.{name}", cfg.bounds[name])
        if not lo < hi:
            raise TouchlabError(f"bounds.{name}=[{lo:g}, {hi:g}]: the minimum must be below the maximum")


def _contacts(lo: float, hi: float) -> Rule:
    def check(key: str, value: Any, cfg: DictConfig) -> None:
        _non_empty("[0.0]")(key, value, cfg)
        Range(lo, hi)(key, value, cfg)
    return check


@dataclass
class CalibrateTaps:
    r_mm: List[float] = rule(_contacts(*CONTACT_RANGES["r_mm"]))
    theta_deg: List[float] = rule(_contacts(*CONTACT_RANGES["theta_deg"]))
    depth_mm: List[float] = rule(_contacts(*CONTACT_RANGES["depth_mm"]))
    lift_mm: List[float] = number(0, 5)


@dataclass
class CalibrateSlides:
    directions_deg: List[float] = number(-360, 360)
    r_mm: float = number(-15, 15)
    depth_mm: float = number(0.1, 5)
    distance_mm: float = number(0, 50, open_lo=True)
    frames: int = integer(1, 200)


@dataclass
class CalibrateTapFrames:
    r_mm: List[float] = number(*CONTACT_RANGES["r_mm"])
    theta_deg: List[float] = number(*CONTACT_RANGES["theta_deg"])
    frames_kept: int = integer(1, 100)
    hysteresis: bool = MISSING


@dataclass
class CalibrateWeights:  # how much each contact kind counts in the fit (0: reported, not fitted)
    tap: float = number(0)
    lift: float = number(0)
    slide: float = number(0)
    frame: float = number(0)
    hysteresis: float = number(0)


@dataclass
class Calibrate(Rig):
    reference: Any = plugin()
    motion: Any = plugin()
    contour_angle_deg: float = number(-360, 360)
    hold_frames: int = integer(0, 100)
    taps: CalibrateTaps = field(default_factory=CalibrateTaps)
    slides: CalibrateSlides = field(default_factory=CalibrateSlides)
    tap_frames: CalibrateTapFrames = field(default_factory=CalibrateTapFrames)
    fit: List[str] = rule(_fitted_keys)
    weights: CalibrateWeights = field(default_factory=CalibrateWeights)
    bounds: Dict[str, List[float]] = field(default_factory=dict)
    max_evaluations: int = integer(1)
    match_dot_size: bool = MISSING
    install: bool = MISSING
    install_dir: Optional[str] = MISSING
    quiver_contacts: int = integer(0)


# ------------------------------------------------------------------ calibrate-real
MAX_REAL_TAPS = 200  # calibrate-real renders every tap for every trial: more would take minutes a trial
THRESHOLD_OFFSET = "threshold_offset"  # the fitted key that is preprocess.threshold's offset, not a sensor key


def _real_taps(key: str, value: Any, cfg: DictConfig) -> None:
    check_number(key, value, 1, integer=True)
    if int(value) > MAX_REAL_TAPS:
        raise TouchlabError(f"{key}={value}: must be at most {MAX_REAL_TAPS} (every trial of the fit renders every "
                            f"tap); pass {key}={MAX_REAL_TAPS} or fewer")


def _fitted_real_keys(key: str, value: Any, cfg: DictConfig) -> None:
    """Every fitted key is a number key of the sensor or threshold_offset (with a preprocess threshold), and
    has its [min, max] bounds, min < max."""
    if not value:
        raise TouchlabError(f"{key}=[]: name at least one key to fit, e.g. {key}=[dot_radius_mm]")
    for name in value:
        if name == THRESHOLD_OFFSET:
            threshold = (cfg.get("preprocess") or {}).get("threshold")
            if not threshold:
                raise TouchlabError(f"{key} lists {THRESHOLD_OFFSET}, the offset of preprocess.threshold, but "
                                    "preprocess has no threshold; set preprocess.threshold=[block, offset]")
        elif name not in cfg.sensor or isinstance(cfg.sensor[name], bool) or \
                not isinstance(cfg.sensor[name], (int, float)):
            raise TouchlabError(f"{key} lists {name!r}, which is neither a number key of sensor={cfg.sensor.name} "
                                f"nor {THRESHOLD_OFFSET}; its keys: "
                                f"{', '.join(k for k in cfg.sensor if not k.startswith('_'))}")
        if name not in cfg.bounds:
            raise TouchlabError(f"{key} lists {name!r} but bounds.{name} is missing: add bounds.{name}=[min,max]")
        lo, hi = check_range(f"bounds.{name}", cfg.bounds[name])
        if not lo < hi:
            raise TouchlabError(f"bounds.{name}=[{lo:g}, {hi:g}]: the minimum must be below the maximum")


@dataclass
class CalibrateRealWeights:  # how much each distance counts in the fit, each divided by its value before the fit
    pin_field: float = number(0)
    image: float = number(0)


@dataclass
class CalibrateRealCompare:
    radius_px: float = number(0, open_lo=True)
    grid_step_px: float = number(0, open_lo=True)
    blur_px: float = number(0)
    rest_taps: int = integer(1)


@dataclass
class CalibrateReal(Rig):
    motion: Any = plugin()
    task: Any = plugin()
    reference_path: str = MISSING
    taps: int = rule(_real_taps)
    contour_angle_deg: float = number(-360, 360)
    preprocess: Any = MISSING  # parsed by jobs.collect.preprocessing
    fit: List[str] = rule(_fitted_real_keys)
    bounds: Dict[str, List[float]] = field(default_factory=dict)
    weights: CalibrateRealWeights = field(default_factory=CalibrateRealWeights)
    compare: CalibrateRealCompare = field(default_factory=CalibrateRealCompare)
    max_evaluations: int = integer(1)
    install: bool = MISSING
    install_dir: Optional[str] = MISSING
    shown_taps: int = integer(0)


# ------------------------------------------------------------------ env (touchlab/EdgeFollow-v0, conf/env.yaml)
def _env_start(key: str, value: Any, cfg: DictConfig) -> None:
    """An episode starts within ±(max_offset_mm − r_init_jitter_mm) of the edge, jitter included."""
    margin = float(cfg.max_offset_mm) - float(cfg.r_init_jitter_mm)
    check_number(key, value, -margin, margin, open_lo=True, open_hi=True)


@dataclass
class EnvRewards:
    progress: float = number(0)
    offset: float = number(0)
    lost: float = number(0)
    completed: float = number(0)


@dataclass
class Env(Rig):
    motion: Any = plugin()
    step_mm: float = number(0, open_lo=True)
    max_dr_mm: float = number(0, open_lo=True)
    max_dtheta_deg: float = number(0, 180, open_lo=True)
    r_init_jitter_mm: float = number(0)
    r_init_mm: float = rule(_env_start)
    random_start: bool = MISSING
    depth_offset_mm: float = number(-10, 10)
    max_offset_mm: float = number(0, open_lo=True)
    max_steps: Optional[int] = integer(1)
    end_tolerance_mm: float = number(0, open_lo=True)
    reward: EnvRewards = field(default_factory=EnvRewards)


# ------------------------------------------------------------------ train-policy (PPO for policy=learned)
@dataclass
class TrainPolicy(Base):
    objects: List[str] = rule(_options_of("object"))
    motions: List[str] = rule(_options_of("motion"))
    env: List[str] = MISSING  # conf/env.yaml overrides, checked by touchlab.envs.env_config
    r_init_jitter_mm: float = number(0, 14.9)
    depth_offset_mm: List[float] = rule(_min_max(-10.0, 10.0))  # not Optional: never null
    noise_r_mm: float = number(0)
    noise_theta_deg: float = number(0, 90)
    reward_angle: float = number(0)
    max_steps: int = integer(1)
    steps: int = integer(1)
    time_limit_min: Optional[float] = number(0, open_lo=True)
    n_steps: int = integer(2)
    batch_size: int = integer(2)
    n_epochs: int = integer(1)
    lr: float = number(0, open_lo=True)
    gamma: float = number(0, 1, open_lo=True)
    gae_lambda: float = number(0, 1)
    ent_coef: float = number(0)
    hidden: List[int] = integer(1)
    log_std_init: float = number(-10, 2)
    eval_episodes: int = integer(1)
    threads: int = integer(1)


SCHEMAS: dict[str, type] = {"train": Train, "collect": Collect, "follow": Follow, "evaluate": Evaluate,
                            "import": Import, "report": Report, "show": Show, "reproduce": Reproduce,
                            "transfer": Transfer, "calibrate": Calibrate, "calibrate-real": CalibrateReal, "env": Env,
                            "translate": Translate, "train-policy": TrainPolicy, "adapt": Adapt,
                            "correct": Correct}

for _job, _schema in SCHEMAS.items():
    ConfigStore.instance().store(name=f"schema_{_job}", node=_schema, provider="touchlab")


def check_config(job: str, cfg: DictConfig, *, resolvable_only: bool = False) -> None:
    """Every ranged, choice and rule field of ``job``'s schema on the composed ``cfg``: one TouchlabError.

    ``resolvable_only``: skip a key whose ``${...}`` needs what only a running job has (``${hydra:...}``)."""
    check_schema(SCHEMAS[job], cfg, resolvable_only=resolvable_only)


def check_schema(schema: type, cfg: DictConfig, *, resolvable_only: bool = False) -> None:
    """The checks in the metadata of every field of the dataclass ``schema`` (nested ones too) on ``cfg``."""
    _check_fields(schema, cfg, cfg, "", resolvable_only)


def _check_fields(schema: type, node: DictConfig, cfg: DictConfig, prefix: str, resolvable_only: bool) -> None:
    for name, check, nested in _checked_fields(schema):
        if name not in node.keys() or OmegaConf.is_missing(node, name):
            continue  # missing (???): cli.check_required names it
        key = prefix + name
        try:
            value = node[name]
        except InterpolationResolutionError:
            if resolvable_only:
                continue
            raise
        if check is not None:
            check(key, value, cfg)
        if nested is not None and isinstance(value, DictConfig):
            _check_fields(nested, value, cfg, f"{key}.", resolvable_only)


@functools.lru_cache(maxsize=None)
def _checked_fields(schema: type) -> tuple[tuple[str, Rule | None, type | None], ...]:
    """(name, check, the dataclass it holds) of each field of ``schema`` with a check or a nested dataclass."""
    hints = typing.get_type_hints(schema)
    found = []
    for spec in dataclasses.fields(schema):
        hint = hints[spec.name]
        nested = next((t for t in (hint, *typing.get_args(hint)) if dataclasses.is_dataclass(t)), None)
        if spec.metadata.get("check") is not None or nested is not None:
            found.append((spec.name, spec.metadata.get("check"), nested))
    return tuple(sorted(found, key=lambda f: _reads_other_keys(f[1])))  # a key's own range before those naming it


def _reads_other_keys(check: Rule | None) -> bool:
    """Whether a check may read other keys (a rule, a range with a key as a bound): checked after the rest."""
    if isinstance(check, Range):
        return isinstance(check.lo, str) or isinstance(check.hi, str)
    return check is not None
