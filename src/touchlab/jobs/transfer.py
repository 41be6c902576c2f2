"""``touchlab transfer``: the sim-to-real benchmark, one parent MLflow run with a child run per step.

Every model is scored on the same real test taps. The reference is trained on the real training taps
(or given as ``reference_model``); "real, N taps" is the same recipe on only the ``labelled_taps`` the
levers may use. Each simulated sensor of ``sensors`` collects ``sim_taps`` taps with the real data's
look (``sim``) and trains a model that never sees a real label. The levers are rows on top of the
last (the base) sensor: ``calibration`` (its constants fitted to the labelled real taps' images),
``randomisation`` (each tap drawn with its own constants), ``translation`` (a real-to-sim image network
trained on the labelled taps and the sim images at their poses, in front of the sim model) and
``finetune`` (the sim model trained further on the labelled taps), ``reading`` (the sim's rig constants,
camera turn and depth offset, fitted from how the sim model misreads the labelled taps,
:mod:`touchlab.reading_calibration`, over ``reading_rounds`` rounds) and ``adapt`` (the sim model's
batch-norm statistics re-estimated on the real training taps' images, no label read: ``touchlab adapt``) and
``correction`` (a polynomial from the sim model's readings of the labelled taps to their labels, ``touchlab
correct``; on the adapted model too when ``adapt`` is on). The transfer gap of a row is its
MAE on the real test taps over the reference's, per target. The table (``transfer.md``, ``transfer.csv``,
``results.json``) and a bar chart of the gaps are written to ``workdir`` and the parent run.
"""
from __future__ import annotations

import csv
import json
import math
import re
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from hydra import compose
from omegaconf import DictConfig, ListConfig

from touchlab import reading_calibration, step_cache
from touchlab.dataset_union import first_taps
from touchlab.device import place_model
from touchlab.errors import TouchlabError
from touchlab.files import atomic_open, atomic_write_text, save_figure
from touchlab.jobs import adapt, calibrate_real, correct, evaluate, model_edit, translate
from touchlab.jobs.evaluate import predict_dataset
from touchlab.jobs.steps import Steps, step_seed
from touchlab.model.store import load_model
from touchlab.schema import check_config
from touchlab.task import Task, task_of
from touchlab.tracking import tracked_run

LEVERS = ("calibration", "randomisation", "translation", "reading", "adapt", "correction", "finetune")
COMBINED = ("calibration", "randomisation", "translation")  # the levers the every-lever row combines
READING_FILE = "reading.json"  # the reading calibration's rounds: each reading and the constants it gave


@dataclass
class Row:
    """One model of the table: what it was trained on, its model file and its metrics on the real test taps."""

    label: str
    trained_on: str
    model: Path
    metrics: dict[str, float] = field(default_factory=dict)
    translator: Path | None = None


class Benchmark:
    """The steps of one benchmark run (``Steps`` with the transfer job's datasets, trainings and scoring)."""

    def __init__(self, cfg: DictConfig, steps: Steps) -> None:
        self.cfg, self.steps = cfg, steps
        self.workdir = Path(str(cfg.workdir))
        self.datasets = self.workdir / "datasets"
        self.rows: list[Row] = []

    def seed(self, step: str) -> str:
        """The ``seed=`` override of step ``step``: its own stream, derived from the job's one seed."""
        return f"seed={step_seed(int(self.cfg.seed), step)}"

    def train(self, label: str, path: Path, extra: Sequence[str] = ()) -> Path:
        """Train the job's recipe (``train`` + ``extra``) on ``path``: the model.pt."""
        return self.steps.train(label, [*map(str, self.cfg.train), *extra, f"path={path}", self.seed(label)])

    def collect(self, label: str, overrides: Sequence[str]) -> Path:
        """A simulated training set with the real data's look: ``sim`` + ``overrides``."""
        return self.steps.collect(label, [*map(str, self.cfg.sim), *overrides, f"taps={int(self.cfg.sim_taps)}",
                                          f"path={self.datasets / label.removeprefix('collect-')}.h5",
                                          self.seed(label)])

    def score(self, row: Row) -> Row:
        """``row``'s model on the real test taps (through its translator, if it has one)."""
        overrides = [f"model_path={row.model}", f"path={self.cfg.real_test}", f"label=transfer-{_slug(row.label)}"]
        if row.translator is not None:
            overrides.append(f"translator_path={row.translator}")
        row.metrics = self.steps.run(f"evaluate-{_slug(row.label)}", evaluate.run, "evaluate", overrides)
        self.rows.append(row)
        return row

    def paired(self, label: str, overrides: Sequence[str], labelled: Path) -> Path:
        """The sim images at the labelled real taps' poses (collect ``poses_from``), tap by tap."""
        return self.steps.collect(label, [*map(str, self.cfg.sim), *overrides, f"poses_from={labelled}",
                                          f"taps={int(self.cfg.labelled_taps)}",
                                          f"path={self.datasets / label.removeprefix('collect-')}.h5",
                                          self.seed(label)])

    def translator(self, label: str, labelled: Path, paired: Path) -> Path:
        """A real-to-sim translator trained on the labelled real taps and their paired sim images."""
        return self.steps.made(label, translate.run, "translate",
                               [f"real={labelled}", f"sim={paired}", f"max_taps={int(self.cfg.labelled_taps)}",
                                *map(str, self.cfg.translate), self.seed(label)],
                               translate.FILE, lambda cfg: [Path(str(cfg.real)), Path(str(cfg.sim))])

    def calibrated(self, label: str, overrides: Sequence[str], labelled: Path) -> list[str]:
        """Collect overrides of the sensor ``overrides`` calibrated against the labelled real taps' images
        (``touchlab calibrate-real``): its fitted sensor keys and the threshold they were fitted with."""
        fitted = self.steps.made(label, calibrate_real.run, "calibrate-real",
                                 [*map(str, self.cfg.sim), *overrides, f"reference_path={labelled}",
                                  f"taps={int(self.cfg.labelled_taps)}", "install=false",
                                  *map(str, self.cfg.calibrate), self.seed(label)],
                                 calibrate_real.FITTED_FILE, lambda cfg: [Path(str(cfg.reference_path))])
        values = json.loads(fitted.read_text())
        threshold = (values.get("preprocess") or {}).get("threshold")
        return [*overrides, *(f"sensor.{key}={value:.6g}" for key, value in values["sensor"].items()),
                *([f"preprocess.threshold={json.dumps(threshold)}"] if threshold else [])]

    def adapted(self, label: str, model: Path) -> Path:
        """``model`` with its batch-norm statistics re-estimated on the images of ``real_train`` (every tap's
        images, none of their labels: ``touchlab adapt``)."""
        return self.steps.made(label, adapt.run, "adapt",
                               [f"model_path={model}", f"path={self.cfg.real_train}", *map(str, self.cfg.adapt)],
                               model_edit.FILE, lambda cfg: [Path(str(cfg.model_path)), Path(str(cfg.path))])

    def corrected(self, label: str, model: Path, labelled: Path) -> Path:
        """``model`` with its readings corrected from the labelled real taps (``touchlab correct``)."""
        return self.steps.made(label, correct.run, "correct",
                               [f"model_path={model}", f"path={labelled}", *map(str, self.cfg.correct)],
                               model_edit.FILE, lambda cfg: [Path(str(cfg.model_path)), Path(str(cfg.path))])

    def labelled(self) -> Path:
        """The first ``labelled_taps`` taps of ``real_train``: all the real labels the levers may use."""
        taps = int(self.cfg.labelled_taps)
        out = self.datasets / f"real_labelled_{taps}.h5"
        source = Path(str(self.cfg.real_train))
        wanted = step_cache.request({"first_taps_of": str(source), "taps": taps}, inputs=[source])
        if step_cache.verdict(out, wanted).reuse:
            return out
        out.unlink(missing_ok=True)
        out.parent.mkdir(parents=True, exist_ok=True)
        step_cache.begin(out, wanted)
        first_taps(source, taps, out)
        step_cache.finish(out, wanted)
        print(f"[touchlab transfer] the {taps} labelled real taps: {out}", flush=True)
        return out


def _reading_lever(bench: "Benchmark", base_name: str, overrides: list[str], base: Row, labelled: Path,
                   task: Task, levers: list[str]) -> None:
    """The reading calibration's rows: ``reading_rounds`` rounds of reading the labelled taps with the latest sim
    model and collecting and training again with the constants that undo its systematic error; the round
    whose model reads the labelled taps best (the mean over targets of its MAE over the base model's) is
    scored, and fine-tuned with the ``finetune`` lever; the base sensor itself (round 0) is kept if no round
    reads them better, so the lever never trades the labelled taps' error up."""
    cfg = bench.cfg
    device = str(cfg.get("device", "auto"))
    sensor_cfg = compose("collect", overrides=bench.steps.overrides("collect", [*map(str, cfg.sim), *overrides])).sensor
    start = {key: float(sensor_cfg.get(key, 0.0)) for key in reading_calibration.KEYS}  # the base sensor's own
    constants = dict(start)
    reading = first = _reading(base.model, labelled, task, device)
    rounds = []
    for k in range(1, int(cfg.reading_rounds) + 1):
        constants, notes = reading_calibration.updated(constants, reading)
        for note in notes:
            print(f"[touchlab transfer] reading {k}: {note}", flush=True)
        print(f"[touchlab transfer] reading {k}: tilt turned {reading.turn_deg:+.1f}° (gain {reading.tilt_gain:.2f}), "
              f"depth read {reading.depth_error_mm:+.2f} mm off on average -> "
              + ", ".join(f"{key}={value:.3g}" for key, value in constants.items()), flush=True)
        sensor = [*overrides, *(f"sensor.{key}={value:.4g}" for key, value in constants.items())]
        data = bench.collect(f"collect-{base_name}-reading-{k}", sensor)
        model = bench.train(f"train-{base_name}-reading-{k}", data, cfg.sim_train)
        reading_before, reading = reading, _reading(model, labelled, task, device)
        rounds.append({"reading": reading_before.as_dict(), "notes": notes, "constants": dict(constants),
                       "sensor_overrides": sensor, "dataset": str(data), "model": str(model),
                       "model_reading": reading.as_dict(), "score": reading.score(first)})
    base_round = {"constants": start, "dataset": base.trained_on, "model": str(base.model), "score": 1.0}
    candidates = [base_round, *rounds]
    best = min(range(len(candidates)), key=lambda i: candidates[i]["score"])  # ties: the earlier, the base first
    chosen = candidates[best]
    atomic_write_text(bench.workdir / READING_FILE, json.dumps(
        {"labelled": str(labelled), "base_reading": first.as_dict(), "rounds": rounds, "chosen_round": best},
        indent=1) + "\n")
    which = "the base sensor (no round reads them better)" if best == 0 else f"round {best} of {len(rounds)}"
    print(f"[touchlab transfer] reading calibration: {which} reads the labelled taps best "
          f"(MAE {chosen['score']:.2f} of the base model's on average; "
          + ", ".join(f"{key}={value:.3g}" for key, value in chosen["constants"].items())
          + f"); {bench.workdir / READING_FILE}", flush=True)
    row = bench.score(Row(f"sim {base_name} + reading calibration", chosen["dataset"], Path(chosen["model"])))
    if "finetune" in levers:
        tuned = bench.train(f"train-{base_name}-reading-finetune", labelled,
                            [*map(str, cfg.finetune_train), f"init_from={chosen['model']}"])
        bench.score(Row(f"sim {base_name} + reading calibration + fine-tune on {cfg.labelled_taps} real taps",
                        f"{row.trained_on} + {labelled}", tuned))


def _reading(model_path: Path, labelled: Path, task: Task, device: str) -> reading_calibration.Reading:
    """How the model at ``model_path`` reads the labelled taps (their middle frames' mean over members)."""
    model = place_model(load_model(str(model_path)), device)
    true, preds, frames = predict_dataset(model, labelled, task=task)
    middle = slice(frames // 2, None, frames)
    return reading_calibration.read(true[middle], preds.mean(axis=0)[middle],
                                    tuple(target.name for target in task.targets))


def _all_levers(bench: "Benchmark", base_name: str, overrides: list[str], calibrated: list[str] | None,
                labelled: Path, levers: list[str]) -> None:
    """The row with every lever on at once: the calibrated sensor (if calibrated), randomised in the keys the
    calibration did not fit, its model behind a translator trained on its own pairs, then fine-tuned."""
    cfg = bench.cfg
    sensor = calibrated if calibrated is not None else overrides
    name = f"{base_name}-all"
    extra = []
    if "randomisation" in levers:
        fitted = {o.split("=", 1)[0].removeprefix("sensor.") for o in sensor if o.startswith("sensor.")}
        kept = {k: v for k, v in _plain(cfg.randomisation).items() if k not in fitted
                and not (k == "preprocess.threshold_offset" and calibrated is not None)}
        if kept:
            extra.append(f"sensor_randomization={_mapping(kept)}")
    data = bench.collect(f"collect-{name}", [*sensor, *extra])
    model = bench.train(f"train-{name}", data, cfg.sim_train)
    translator = None
    if "translation" in levers:
        paired = bench.paired(f"collect-{name}-paired", sensor, labelled)
        translator = bench.translator(f"translate-{name}", labelled, paired)
    on = [lever for lever in COMBINED if lever in levers]
    bench.score(Row(f"sim {base_name} + {' + '.join(on)}", str(data), model, translator=translator))
    if "finetune" in levers:
        tuned = bench.train(f"train-{name}-finetune", labelled, [*map(str, cfg.finetune_train), f"init_from={model}"])
        bench.score(Row(f"sim {base_name} + {' + '.join(on)} + fine-tune on {cfg.labelled_taps} real taps",
                        f"{data} + {labelled}", tuned))


def _slug(label: str) -> str:
    """``label`` as a step, run and metric name: lower case, runs of other characters as one ``-``."""
    return re.sub(r"[^a-z0-9]+", "-", label.lower()).strip("-")


def _check_inputs(cfg: DictConfig) -> None:
    """Refuse, before any step, a missing real dataset, an unknown lever or a bad ``sensors`` list."""
    for key in ("real_train", "real_test"):
        if not Path(str(cfg[key])).is_file():
            raise TouchlabError(f"{key}={cfg[key]} does not exist; import the real data first (conf/transfer.yaml "
                                f"shows the two `touchlab import` commands) or pass {key}=PATH")
    unknown = [str(lever) for lever in cfg.levers if lever not in LEVERS]
    if unknown:
        raise TouchlabError(f"levers={list(cfg.levers)}: {', '.join(unknown)} is not a lever; use {', '.join(LEVERS)}")
    sensor_variants(cfg)


def _check_adaptable(cfg: DictConfig, steps: Steps) -> None:
    """Refuse, before any step, the adapt lever on models whose config turns batch norm off."""
    if "adapt" not in cfg.levers:
        return
    model = compose("train", overrides=steps.overrides("train", [*map(str, cfg.train)])).model
    if model.get("batch_norm") is False:
        raise TouchlabError(f"levers={list(cfg.levers)}: the adapt lever re-estimates batch-norm statistics, and "
                            f"the models trained here have none (model {model.get('name')}: batch_norm=false); "
                            "add model.batch_norm=true to train=[...], or leave adapt out of levers")


def sensor_variants(cfg: DictConfig) -> dict[str, list[str]]:
    """``sensors`` as {name: collect overrides}, checked: at least one, each with a name of its own."""
    example = 'sensors=[{name:hex,overrides:["sensor.pin_rings=12"]}]'
    if not cfg.sensors:
        raise TouchlabError(f"sensors=[]: name at least one simulated sensor, e.g. {example}")
    variants: dict[str, list[str]] = {}
    for item in cfg.sensors:
        if not isinstance(item, DictConfig) or "name" not in item or _slug(str(item.name)) != str(item.name):
            raise TouchlabError(f"sensors: {item!r} must be {{name: NAME, overrides: [...]}} with a name of "
                                f"letters, digits and '-', e.g. {example}")
        if str(item.name) in variants:
            raise TouchlabError(f"sensors: the name {item.name!r} is given twice; give each sensor its own")
        variants[str(item.name)] = [str(o) for o in item.get("overrides") or []]
    return variants


def run(cfg: DictConfig) -> dict[str, dict[str, float]]:
    """The benchmark: every row's metrics on the real test taps, by row label."""
    check_config("transfer", cfg)
    _check_inputs(cfg)
    task = task_of(cfg.task)
    levers = [str(lever) for lever in cfg.levers]
    sensors = sensor_variants(cfg)
    total = 2 * (2 - bool(cfg.reference_model)) + 3 * len(sensors) + 3 * len(levers) + 8 \
        + (3 * int(cfg.reading_rounds) if "reading" in levers else 0)
    steps = Steps(cfg, total=total, job="transfer")
    _check_adaptable(cfg, steps)
    bench = Benchmark(cfg, steps)
    began = time.perf_counter()
    with tracked_run(cfg, "transfer", run_name=f"transfer-{cfg.name}") as parent:
        labelled = bench.labelled()
        reference = Path(str(cfg.reference_model)) if cfg.reference_model else \
            bench.train("train-real", Path(str(cfg.real_train)))
        reference_row = bench.score(Row("real, all taps (reference)", str(cfg.real_train), reference))
        bench.score(Row(f"real, {cfg.labelled_taps} taps", str(labelled),
                        bench.train("train-real-labelled", labelled)))
        base = None
        for name, overrides in sensors.items():
            data = bench.collect(f"collect-{name}", overrides)
            base = bench.score(Row(f"sim {name}", str(data), bench.train(f"train-{name}", data, cfg.sim_train)))
        base_name = list(sensors)[-1]
        calibrated = bench.calibrated(f"calibrate-real-{base_name}", sensors[base_name], labelled) \
            if "calibration" in levers else None
        if calibrated is not None:
            data = bench.collect(f"collect-{base_name}-calibrated", calibrated)
            bench.score(Row(f"sim {base_name} + calibration", str(data),
                            bench.train(f"train-{base_name}-calibrated", data, cfg.sim_train)))
        if "randomisation" in levers:
            data = bench.collect(f"collect-{base_name}-randomised",
                                 [*sensors[base_name], f"sensor_randomization={_mapping(cfg.randomisation)}"])
            bench.score(Row(f"sim {base_name} + randomisation", str(data),
                            bench.train(f"train-{base_name}-randomised", data, cfg.sim_train)))
        if "translation" in levers:
            paired = bench.paired(f"collect-{base_name}-paired", sensors[base_name], labelled)
            translator = bench.translator(f"translate-{base_name}", labelled, paired)
            bench.score(Row(f"sim {base_name} + translation", base.trained_on, base.model, translator=translator))
        if "reading" in levers:
            _reading_lever(bench, base_name, sensors[base_name], base, labelled, task, levers)
        adapted = None
        if "adapt" in levers:
            adapted = bench.score(Row(f"sim {base_name} + batch statistics of the real images", f"{base.trained_on} "
                                      f"(batch statistics: {cfg.real_train}'s images)",
                                      bench.adapted(f"adapt-{base_name}", base.model)))
        if "correction" in levers:
            for start, name in [(base, base_name), *([(adapted, f"{base_name}-adapted")] if adapted else [])]:
                bench.score(Row(f"{start.label} + reading correction from {cfg.labelled_taps} real taps",
                                f"{start.trained_on} (readings corrected on {labelled})",
                                bench.corrected(f"correct-{name}", start.model, labelled)))
        if "finetune" in levers:
            tuned = bench.train(f"train-{base_name}-finetune", labelled,
                                [*map(str, cfg.finetune_train), f"init_from={base.model}"])
            bench.score(Row(f"sim {base_name} + fine-tune on {cfg.labelled_taps} real taps",
                            f"{base.trained_on} + {labelled}", tuned))
        if len([lever for lever in levers if lever in COMBINED]) > 1:
            _all_levers(bench, base_name, sensors[base_name], calibrated, labelled, levers)
        table = _table(bench.rows, reference_row, task)
        _write(bench, table, task, reference_row, time.perf_counter() - began, parent is not None)
    print(f"\n{table}\n[touchlab transfer] everything is in {bench.workdir}"
          + (f"; MLflow parent run {parent.info.run_id}" if parent is not None else ""))
    return {row.label: row.metrics for row in bench.rows}


def _plain(value: object) -> object:
    """An OmegaConf node as plain Python data (anything else as it is)."""
    from omegaconf import OmegaConf

    return OmegaConf.to_container(value, resolve=True) if isinstance(value, (DictConfig, ListConfig)) else value


def _mapping(value: object) -> str:
    """A mapping as one Hydra override value (``{key: [low, high], crop: [...], ...}``)."""
    plain = _plain(value)
    if not isinstance(plain, dict) or not plain:
        raise TouchlabError(f"{plain!r} must be a mapping, e.g. randomisation={{dot_radius_mm: [0.4, 0.5]}}")
    return "{" + ",".join(f"{key}:{json.dumps(_plain(item))}" for key, item in plain.items()) + "}"


def gaps(row: Row, reference: Row, task: Task) -> dict[str, float]:
    """``row``'s transfer gap per target: its MAE over the reference's (nan where either is missing)."""
    out = {}
    for target in task.targets:
        mine, ref = row.metrics.get(f"mae_{target.key}", math.nan), reference.metrics.get(f"mae_{target.key}", math.nan)
        out[target.key] = mine / ref if ref and not math.isnan(ref) else math.nan
    return out


def _table(rows: list[Row], reference: Row, task: Task) -> str:
    """The Markdown table of every row: MAE per target on the real test taps, and the gaps."""
    units = {"deg": "°"}
    heads = [f"MAE {t.symbol} ({units.get(t.unit, t.unit)})" for t in task.targets]
    heads += [f"gap {t.symbol}" for t in task.targets]
    lines = [f"## Transfer to the real test taps, {task.describe()}", "",
             "| model | " + " | ".join(heads) + " |", "|---|" + "---|" * len(heads)]
    for row in rows:
        maes = [f"{row.metrics.get(f'mae_{t.key}', math.nan):.{3 if t.unit == 'mm' else 2}f}" for t in task.targets]
        gap = [f"{g:.1f}" for g in gaps(row, reference, task).values()]
        lines.append(f"| {row.label} | " + " | ".join(maes + gap) + " |")
    lines += ["", "gap: the row's MAE over the reference's (real, all taps), per target."]
    return "\n".join(lines) + "\n"


def _gap_figure(rows: list[Row], reference: Row, task: Task):  # noqa: ANN202 - a matplotlib Figure
    """Bars of every row's transfer gap per target, on a log scale with the reference's 1 drawn."""
    import matplotlib.pyplot as plt
    import numpy as np

    fig, ax = plt.subplots(figsize=(1.6 + 1.1 * len(rows), 3.6))
    width = 0.8 / len(task.targets)
    x = np.arange(len(rows))
    for k, target in enumerate(task.targets):
        values = [gaps(row, reference, task)[target.key] for row in rows]
        ax.bar(x + (k - (len(task.targets) - 1) / 2) * width, values, width, label=target.symbol)
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_yscale("log")
    ax.set_xticks(x, [row.label for row in rows], rotation=25, ha="right", fontsize=8)
    ax.set_ylabel("transfer gap (MAE / reference MAE)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def _write(bench: Benchmark, table: str, task: Task, reference: Row, seconds: float, tracked: bool) -> None:
    """The table, CSV, JSON and chart into ``workdir``, and onto the parent run when tracked."""
    workdir = bench.workdir
    atomic_write_text(workdir / "transfer.md", table)
    with atomic_open(workdir / "transfer.csv", "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["model", "trained_on", "model_path", *(f"mae_{t.key}" for t in task.targets),
                         *(f"gap_{t.key}" for t in task.targets)])
        for row in bench.rows:
            writer.writerow([row.label, row.trained_on, str(row.model),
                             *(row.metrics.get(f"mae_{t.key}", math.nan) for t in task.targets),
                             *gaps(row, reference, task).values()])
    atomic_write_text(workdir / "results.json", json.dumps(
        {"name": str(bench.cfg.name), "seconds_total": seconds, "seconds": bench.steps.timings,
         "rows": {row.label: {"trained_on": row.trained_on, "model": str(row.model), "metrics": row.metrics,
                              "gap": gaps(row, reference, task)} for row in bench.rows}}, indent=1) + "\n")
    import matplotlib.pyplot as plt

    figure = _gap_figure(bench.rows, reference, task)
    save_figure(figure, workdir / "transfer_gap.png")
    plt.close(figure)
    if tracked:
        import mlflow

        mlflow.log_text(table, "transfer.md")
        for name in ("transfer.csv", "results.json", "transfer_gap.png"):
            mlflow.log_artifact(str(workdir / name))
        for row in bench.rows:
            for key, value in gaps(row, reference, task).items():
                mlflow.log_metric(f"gap_{_slug(row.label).replace('-', '_')}_{key}", value)
        mlflow.log_metric("seconds_total", seconds)
