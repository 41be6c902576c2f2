"""``touchlab calibrate``: fit the fast sensor's constants to the soft-pad reference (issue: sensor fidelity).

Runs a fixed set of edge contacts (presses over r, θ and depth; slides in four directions; the
kept frames of whole dynamic taps, as a dataset keeps them, and optionally their way-up − way-down
differences) through ``reference``
(``tactip_flex``) once and through ``sensor`` (``tactip_sim``) for every trial set of constants,
compares the pin-displacement fields, keeps the constants that match best and writes them as a new
sensor option, ``<sensor>_calibrated``, into the run folder and (with ``install=true``) into the
user's config folder (``$TOUCHLAB_CONF``, else ``./touchlab_conf``), where every job finds it as
``sensor=<sensor>_calibrated``. The packaged configs are never written. Before/after similarities,
per-contact numbers and a quiver plot of the fields go to MLflow.
"""
from __future__ import annotations

import csv
import datetime
import json
import math
import re
import time
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf
from tqdm import tqdm

from touchlab.calibration import (Contact, contact_set, fit_constants, measure_fields, relative_error, similarities,
                                  size_ratios)
from touchlab.config_dirs import USER_CONF_DEFAULT, USER_CONF_ENV, conf_dirs, user_conf_dir
from touchlab.errors import TouchlabError
from touchlab.files import atomic_open, atomic_write_text
from touchlab.motion import Motion
from touchlab.plugins import build_kind
from touchlab.rig import build_rig
from touchlab.schema import check_config
from touchlab.sensor.base import SensorBackend
from touchlab.tracking import log_figure, run_dir, tracked_run

CALIBRATION_NOTE = "# calibration:"
KINDS = ("tap", "lift", "slide", "frame", "hysteresis")  # Contact.kind: presses, lifts, slides, tap frames, up − down


def contacts_from(cfg: DictConfig, motion: Motion) -> list[Contact]:
    """The contact set of ``cfg``, its whole taps pressed to the motion's contact depth."""
    depth = motion.contact_depth
    if depth is None:
        raise TouchlabError(f"motion={motion.name} has no contact depth, which calibrate's tap frames are taken at; "
                            "use a motion with one (e.g. motion=tap)")
    return contact_set(list(cfg.taps.r_mm), list(cfg.taps.theta_deg), list(cfg.taps.depth_mm),
                       list(cfg.slides.directions_deg), float(cfg.slides.r_mm), float(cfg.slides.depth_mm),
                       float(cfg.slides.distance_mm), int(cfg.slides.frames), list(cfg.taps.get("lift_mm") or []),
                       list(cfg.tap_frames.r_mm or []), list(cfg.tap_frames.theta_deg or []),
                       int(cfg.tap_frames.frames_kept), depth * 1e3,
                       bool(cfg.tap_frames.hysteresis))


def _mean_dot_radius(sensor: SensorBackend) -> float:
    """Mean radius (pixels) of a sensor's pin dots with no contact; NaN for one that draws no dots."""
    radii = sensor.reference_dot_radii
    return float("nan") if radii is None else float(np.mean(radii))


def _require_pins(sensor: SensorBackend, role: str, name: str) -> None:
    """Calibration compares marker fields: refuse, naming it, a sensor that reports no markers."""
    if not sensor.has_pins():
        raise TouchlabError(f"{role}={name} reports no marker (pin) positions (reference_pins/last_pins), which "
                            "calibrate compares; choose sensors that track markers (e.g. sensor=tactip_sim "
                            "reference=tactip_flex)")


def run(cfg: DictConfig) -> dict[str, float]:
    check_config("calibrate", cfg)
    out = run_dir()
    out.mkdir(parents=True, exist_ok=True)
    tap = build_kind("motion", cfg.motion)
    contacts = contacts_from(cfg, tap)
    kinds = np.array([c.kind for c in contacts])
    weights = [float(cfg.weights[k]) for k in kinds]
    if not any(weights):
        raise TouchlabError(f"weights={OmegaConf.to_container(cfg.weights)}: every contact of this set has weight 0, "
                            f"so nothing would be fitted; give {', '.join(sorted(set(kinds)))} a weight > 0")
    fitted_keys = [str(k) for k in cfg.fit]
    with tracked_run(cfg, "calibrate", run_name=f"calibrate-{cfg.sensor.name}-to-{cfg.reference.name}") as mlrun, \
            build_rig(cfg) as rig:
        contour = rig.object.contour
        index = contour.index_facing(math.radians(float(cfg.contour_angle_deg)))
        reference = rig.build_sensor(cfg.reference)
        _require_pins(rig.sensor, "sensor", cfg.sensor.name)
        _require_pins(reference, "reference", cfg.reference.name)
        reference_dots = _mean_dot_radius(reference)
        if cfg.match_dot_size and (not np.isfinite(reference_dots) or "dot_radius_mm" not in cfg.sensor):
            raise TouchlabError(f"match_dot_size=true: reference={cfg.reference.name} draws no pin dots or "
                                f"sensor={cfg.sensor.name} has no dot_radius_mm to set; use match_dot_size=false")
        how = {"tap": tap, "hold_frames": int(cfg.hold_frames), "frames_kept": int(cfg.tap_frames.frames_kept)}
        began = time.perf_counter()
        target = measure_fields(rig.robot, reference, contour, index,
                                tqdm(contacts, desc=f"reference {cfg.reference.name}", unit="contact"), **how)
        reference_seconds = time.perf_counter() - began
        reference_pins = np.asarray(reference.reference_pins)
        reference.close()

        def measure(values: dict[str, float]) -> list[np.ndarray]:
            sensor_cfg = OmegaConf.merge(cfg.sensor, values)
            sensor = rig.build_sensor(sensor_cfg)
            try:
                return measure_fields(rig.robot, sensor, contour, index, contacts, **how)
            finally:
                sensor.close()

        def dot_size_ratio(values: dict[str, float]) -> float:
            sensor = rig.build_sensor(OmegaConf.merge(cfg.sensor, values))
            try:
                return _mean_dot_radius(sensor) / reference_dots
            finally:
                sensor.close()

        start = {k: float(cfg.sensor[k]) for k in fitted_keys}
        before = measure(start)
        bounds = {k: (float(cfg.bounds[k][0]), float(cfg.bounds[k][1])) for k in fitted_keys}
        bar = tqdm(total=int(cfg.max_evaluations), desc="fit", unit="trial")

        def progress(count: int, best: float) -> None:
            bar.n = min(count, bar.total)
            bar.set_postfix(error=f"{best:.3f}")
            bar.refresh()

        fit = fit_constants(measure, target, start, bounds, int(cfg.max_evaluations), progress, weights)
        bar.close()
        values = dict(fit.values)
        dot_sizes = {"dot_size_ratio_before": dot_size_ratio(start), "dot_size_ratio_after": dot_size_ratio(values)}
        if cfg.match_dot_size:  # the dots' size does not move a pin, so it is set after the fit, in closed form
            values["dot_radius_mm"] = float(cfg.sensor.dot_radius_mm) / dot_sizes["dot_size_ratio_after"]
            dot_sizes["dot_size_ratio_after"] = dot_size_ratio(values)
        cos_before, cos_after = similarities(target, before), similarities(target, fit.fields)
        size_before, size_after = size_ratios(target, before), size_ratios(target, fit.fields)
        metrics = _metrics(cos_before, cos_after, kinds, relative_error(target, before, weights), fit.error)
        for kind in KINDS:
            mask = kinds == kind  # as weights: this kind's contacts alone, each alike
            if mask.any():
                metrics[f"error_before_{_plural(kind)}"] = relative_error(target, before, mask)
                metrics[f"error_after_{_plural(kind)}"] = relative_error(target, fit.fields, mask)
        fields = kinds != "hysteresis"
        metrics.update({"size_ratio_before": float(np.nanmean(size_before[fields])),
                        "size_ratio_after": float(np.nanmean(size_after[fields]))})
        metrics.update(dot_sizes)
        metrics.update({f"fitted_{k}": v for k, v in values.items()})
        metrics.update({"evaluations": float(fit.evaluations), "reference_seconds": reference_seconds,
                        "reference_contacts_per_s": len(contacts) / reference_seconds})
        option_text = calibrated_option(cfg, values, _provenance(cfg, metrics, mlrun))
        yaml_path = atomic_write_text(out / f"{option_name(cfg)}.yaml", option_text)
        _write_contacts_csv(out / "contacts.csv", contacts, cos_before, cos_after, size_before, size_after)
        from touchlab.plots import pin_field_quiver

        shown = _quiver_selection(contacts, int(cfg.quiver_contacts))
        panels = [(f"{contacts[i].label}\ncos {cos_before[i]:.2f} → {cos_after[i]:.2f}",
                   [(cfg.reference.name, target[i], "tab:red"), ("before", before[i], "tab:gray"),
                    ("after", fit.fields[i], "tab:blue")]) for i in shown]
        if panels:
            fig = pin_field_quiver(reference_pins, panels, rig.sensor.image_shape, scale=2.0)
            log_figure(fig, "pin_fields.png", local_dir=out)
        installed = install(cfg, option_text) if cfg.install else None
        if mlrun is not None:
            import mlflow

            mlflow.log_metrics(metrics)
            mlflow.log_artifact(str(out / "contacts.csv"))
            mlflow.log_artifact(str(yaml_path))
    untouched = int(metrics["untouched_contacts"])
    tap_count = len({(c.r, c.theta) for c in contacts if c.kind == "frame"})
    print(f"[touchlab calibrate] {len(contacts)} contacts ({int((kinds == 'tap').sum())} presses, "
          f"{int((kinds == 'lift').sum())} lifts, {int((kinds == 'slide').sum())} slides, "
          f"{int((kinds == 'frame').sum())} kept frames of {tap_count} taps"
          + (f", {int((kinds == 'hysteresis').sum())} of their way-up − way-down differences"
             if (kinds == "hysteresis").any() else "") + "); "
          f"reference {cfg.reference.name} took {reference_seconds:.0f} s"
          + (f"; {untouched} touched nothing in either sensor and are left out of the means" if untouched else ""))
    print(f"[touchlab calibrate] mean cosine similarity {metrics['cosine_before']:.3f} -> {metrics['cosine_after']:.3f} "
          f"(presses {metrics['cosine_before_taps']:.3f} -> {metrics['cosine_after_taps']:.3f}, "
          + (f"lifts {metrics['cosine_before_lifts']:.3f} -> {metrics['cosine_after_lifts']:.3f}, "
             if "cosine_after_lifts" in metrics else "")
          + f"slides {metrics['cosine_before_slides']:.3f} -> {metrics['cosine_after_slides']:.3f}"
          + (f", tap frames {metrics['cosine_before_frames']:.3f} -> {metrics['cosine_after_frames']:.3f}"
             if "cosine_after_frames" in metrics else "")
          + (f", hysteresis {metrics['cosine_before_hysteresis']:.3f} -> {metrics['cosine_after_hysteresis']:.3f}"
             if "cosine_after_hysteresis" in metrics else "") + "); "
          f"field error {metrics['error_before']:.3f} -> {metrics['error_after']:.3f}, field size "
          f"{cfg.sensor.name}/{cfg.reference.name} {metrics['size_ratio_before']:.2f} -> "
          f"{metrics['size_ratio_after']:.2f} after {fit.evaluations} trials; dot size at rest "
          f"{metrics['dot_size_ratio_before']:.3f} -> {metrics['dot_size_ratio_after']:.3f} of the reference's")
    print("[touchlab calibrate] fitted: " + ", ".join(f"{k}={v:.4g}" for k, v in values.items()))
    print(f"[touchlab calibrate] wrote the sensor option {option_name(cfg)}: {yaml_path}"
          + (f" and {installed}" if installed else ""))
    if installed:
        folder = installed.parent.parent
        print(f"[touchlab calibrate] use it with sensor={option_name(cfg)}: "
              + (f"from {folder.parent} as it is (./{USER_CONF_DEFAULT} is read there), from anywhere else "
                 if folder == Path(USER_CONF_DEFAULT).resolve() else "")
              + f"with `touchlab JOB --config-dir {folder} sensor={option_name(cfg)}` or {USER_CONF_ENV}={folder}")
    return metrics


def _plural(kind: str) -> str:
    """The metric-name form of a contact kind: taps, lifts, slides, frames, hysteresis."""
    return kind if kind.endswith("s") else kind + "s"


def _metrics(cos_before: np.ndarray, cos_after: np.ndarray, kinds: np.ndarray, error_before: float,
             error_after: float) -> dict[str, float]:
    """Mean cosines overall (over the fields: hysteresis differences only in their own) and per kind;
    contacts that moved no pin in either sensor (NaN) are left out."""
    untouched = np.isnan(cos_before) & np.isnan(cos_after)
    fields = kinds != "hysteresis"
    metrics = {"cosine_before": float(np.nanmean(cos_before[fields])),
               "cosine_after": float(np.nanmean(cos_after[fields])),
               "error_before": error_before, "error_after": error_after,
               "untouched_contacts": float(untouched.sum())}
    for kind in KINDS:
        chosen = (kinds == kind) & ~untouched
        if chosen.any():
            metrics[f"cosine_before_{_plural(kind)}"] = float(np.nanmean(cos_before[chosen]))
            metrics[f"cosine_after_{_plural(kind)}"] = float(np.nanmean(cos_after[chosen]))
            metrics[f"cosine_after_{_plural(kind)}_min"] = float(np.nanmin(cos_after[chosen]))
    return metrics


def _quiver_selection(contacts: list[Contact], count: int) -> list[int]:
    """Up to ``count`` contacts spread over the set, the slides always among them."""
    slides = [i for i, c in enumerate(contacts) if c.kind == "slide"]
    taps = [i for i, c in enumerate(contacts) if c.kind != "slide"]
    keep = max(0, count - len(slides))
    chosen = [taps[int(round(j))] for j in np.linspace(0, len(taps) - 1, keep)] if keep and taps else []
    return sorted(set(chosen)) + slides[:count]


def _write_contacts_csv(path: Path, contacts: list[Contact], cos_before: np.ndarray, cos_after: np.ndarray,
                        size_before: np.ndarray, size_after: np.ndarray) -> None:
    """One row per contact: cosine before and after, then field size (fast / reference) before and after."""
    columns = (cos_before, cos_after, size_before, size_after)
    with atomic_open(path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["kind", "r_mm", "theta_deg", "depth_mm", "lift_mm", "slide_direction_deg", "frame",
                         "cosine_before", "cosine_after", "size_ratio_before", "size_ratio_after"])
        for i, c in enumerate(contacts):
            direction = "" if c.slide_direction is None else f"{math.degrees(c.slide_direction):.0f}"
            writer.writerow([c.kind, f"{c.r * 1e3:g}", f"{math.degrees(c.theta):g}", f"{c.depth * 1e3:g}",
                             f"{c.lift * 1e3:g}", direction, "" if c.frame is None else c.frame + 1,
                             *("" if np.isnan(col[i]) else f"{col[i]:.4f}" for col in columns)])


def _provenance(cfg: DictConfig, metrics: dict[str, float], mlrun: object) -> str:
    run_id = getattr(getattr(mlrun, "info", None), "run_id", None)
    return (f"calibrated to {cfg.reference.name} by touchlab calibrate on {datetime.date.today()}"
            f"{f' (MLflow run {run_id})' if run_id else ''}: mean pin-field cosine "
            f"{metrics['cosine_before']:.3f} -> {metrics['cosine_after']:.3f}")


def option_name(cfg: DictConfig, suffix: str = "_calibrated") -> str:
    """The calibrated sensor option's name: ``tactip_sim`` -> ``tactip_sim_calibrated`` (a calibrated one keeps its name)."""
    name = str(cfg.sensor.name)
    return name if name.endswith(suffix) else f"{name}{suffix}"


def sensor_file(cfg: DictConfig) -> Path | None:
    """The YAML file of ``cfg.sensor``'s option in the config folders (None for a plugin's stored config)."""
    return next((root / "sensor" / f"{cfg.sensor.name}.yaml" for root in conf_dirs()
                 if (root / "sensor" / f"{cfg.sensor.name}.yaml").is_file()), None)


def calibrated_option(cfg: DictConfig, values: dict[str, float], note: str, name: str | None = None,
                      carried: dict[str, Any] | None = None,
                      settings: str = "bounds and contacts: the calibrate config") -> str:
    """The YAML of the new sensor option ``name`` (default :func:`option_name`): the sensor's own file with
    the fitted ``values``, the ``carried`` ones (keys the calibration's config set otherwise than the file,
    which the fit was made with) and a new ``name``.

    Each fitted line keeps its comment and gains a "calibrated" mark; one ``# calibration:`` line (``note``:
    where the values came from) after the file's header comment. A sensor without a YAML file (a plugin's
    stored config) is written out whole instead.
    """
    name = name or option_name(cfg)
    carried = dict(carried or {})
    source = sensor_file(cfg)
    fitted = {k: round(v, 4) for k, v in values.items()}
    if source is None:
        sensor = OmegaConf.to_container(OmegaConf.merge(cfg.sensor, {**carried, **fitted, "name": name}))
        return f"{CALIBRATION_NOTE} {note}\n" + OmegaConf.to_yaml(sensor)
    lines = [line for line in source.read_text().splitlines() if not line.startswith(CALIBRATION_NOTE)]
    for key, value in {**carried, **values, "name": name}.items():
        pattern = re.compile(rf"^{re.escape(key)}:(\s*)([^#]*?)(\s*)(#.*)?$")
        matches = [i for i, line in enumerate(lines) if pattern.match(line)]
        if not matches:
            raise TouchlabError(f"{source} has no line '{key}: ...' to write the calibrated value into")
        i = matches[0]
        if key == "name":
            lines[i] = f"name: {value}"
            continue
        comment = (pattern.match(lines[i]).group(4) or "#").removesuffix(" (calibrated)")
        if key not in values:
            text = f"{key}: {json.dumps(value)}"
            lines[i] = f"{text:<28} {comment}" if comment != "#" else text
            continue
        head = f"{key}: {round(value, 4):g}"
        lines[i] = f"{head:<28} {comment} (calibrated)" if comment != "#" else f"{head:<28} # (calibrated)"
    header = next((i for i, line in enumerate(lines) if not line.startswith("#")), len(lines))
    lines.insert(header, f"{CALIBRATION_NOTE} {note}; fitted {', '.join(values)} to {source.name}"
                         + (f" with {', '.join(carried)} as set" if carried else "") + f" ({settings})")
    return "\n".join(lines) + "\n"


def install(cfg: DictConfig, text: str, name: str | None = None) -> Path:
    """Write the calibrated option ``name`` (default :func:`option_name`) into the user's config folder
    (created if missing); never the packaged configs."""
    folder = Path(cfg.install_dir).expanduser().resolve() if cfg.get("install_dir") else (
        user_conf_dir() or Path(USER_CONF_DEFAULT).resolve())
    return atomic_write_text(folder / "sensor" / f"{name or option_name(cfg)}.yaml", text)
