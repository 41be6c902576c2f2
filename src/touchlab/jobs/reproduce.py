"""``touchlab reproduce``: the paper's protocol as one parent MLflow run with a child run per step.

Steps: collect the training and test taps on the disk's 12 o'clock edge, train each model, evaluate
each on the test taps, follow contours for every Table 1 row and object run (tapping with cnn_a,
sliding with cnn_b), then report. Collect, train and evaluate get the job's ``task`` (edge_2d, the
paper's, by default). Each step is the ordinary job (``collect``, ``train``,
``evaluate``, ``follow``, ``report``) composed from its own config plus the preset's overrides,
writing into its own folder under ``workdir``.
"""
from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hydra import compose
from omegaconf import DictConfig, OmegaConf

from touchlab.config import conf_dirs
from touchlab.dataset_union import union
from touchlab.files import atomic_write_text
from touchlab.jobs import collect, evaluate, follow, report, train
from touchlab.schema import check_config
from touchlab.task import Target, Task, task_of
from touchlab.tracking import step_dir, tracked_run


class Steps:
    """Runs and times the protocol's steps, printing progress (step k of n) as it goes."""

    def __init__(self, cfg: DictConfig, total: int) -> None:
        self.cfg, self.total, self.done = cfg, total, 0
        self.timings: dict[str, float] = {}
        self.workdir = Path(str(cfg.workdir))

    def run(self, label: str, job: Callable[[DictConfig], Any], job_name: str, overrides: list[str]) -> Any:
        self.done += 1
        print(f"\n[touchlab reproduce] step {self.done}/{self.total}: {label}", flush=True)
        common = [f"tracking.uri={self.cfg.tracking.uri}", f"paths.outputs={self.cfg.paths.outputs}"]
        if job_name in ("collect", "train", "evaluate"):
            common.append(f"task={self.cfg.task.name}")
        sub_cfg = compose(job_name, overrides=common + list(self.cfg.overrides) + overrides)
        began = time.perf_counter()
        with step_dir(self.workdir / "steps" / label):
            result = job(sub_cfg)
        self.timings[label] = time.perf_counter() - began
        return result


def run(cfg: DictConfig) -> dict[str, dict[str, float]]:
    check_config("reproduce", cfg)
    preset = cfg.preset
    datasets = Path(str(cfg.workdir)) / "datasets"
    models = list(preset.models)
    train_settings = [f"{key}={value}" for key, value in preset.train.items()]
    experiments = follow_experiments(list(preset.follow))
    ranges = [str(r) for r in preset.get("range_collections", [])]
    policies = [str(p) for p in preset.get("policies", ["servo"])]
    members = int(preset.get("ensemble", 1)) if ranges else 0
    steps = Steps(cfg, total=2 + len(ranges) + 2 * len(models) + len(models) * members
                  + len(experiments) * len(policies) + 1)
    results: dict[str, dict[str, float]] = {}
    model_paths: dict[str, Path] = {}
    began = time.perf_counter()
    with tracked_run(cfg, "reproduce", run_name=f"reproduce-{preset.name}") as parent:
        for name, taps, seed in (("train", preset.train_taps, cfg.seed), ("test", preset.test_taps, int(cfg.seed) + 1)):
            steps.run(f"collect-{name}", collect.run, "collect",
                      [f"dataset={name}", f"taps={taps}", f"seed={seed}", f"datasets_dir={datasets}"])
        for k, overrides in enumerate(ranges):
            steps.run(f"collect-range{k}", collect.run, "collect",
                      [f"dataset=range{k}", f"taps={preset.range_taps or preset.train_taps}",
                       f"seed={int(cfg.seed) + 10 + k}", f"datasets_dir={datasets}", *overrides.split()])
        if ranges and not (datasets / "ranges.h5").exists():
            union([datasets / "train.h5", *(datasets / f"range{k}.h5" for k in range(len(ranges)))],
                  datasets / "ranges.h5")
        for model in models:
            model_paths[model] = steps.run(f"train-{model}", train.run, "train",
                                           [f"model={model}", f"datasets_dir={datasets}", "dataset=train",
                                            *train_settings])
            results[model] = steps.run(f"evaluate-{model}", evaluate.run, "evaluate",
                                       [f"model_path={model_paths[model]}", f"datasets_dir={datasets}",
                                        "dataset=test", f"label=evaluate-{model}"])
        range_paths = {model: [steps.run(f"train-{model}-ranges{m}", train.run, "train",
                                         [f"model={model}", f"datasets_dir={datasets}", "dataset=ranges",
                                          f"seed={int(cfg.seed) + m}", *train_settings]) for m in range(members)]
                       for model in models} if ranges else {}
        for policy in policies:
            # servo follows with the paper's training; any other policy with the ranges' (an ensemble if several)
            chosen = {m: model_paths[m] for m in models} if policy == "servo" or not ranges else \
                {m: (f"[{','.join(map(str, p))}]" if len(p) > 1 else p[0]) for m, p in range_paths.items()}
            tap_model = chosen.get(str(preset.tap_model))
            slide_model = chosen.get(str(preset.slide_model), tap_model)
            for name in experiments:
                label = name if policy == "servo" else f"{name}-{policy}"
                steps.run(label, follow.run, "follow",
                          [f"+experiment={name}", f"model_path_tap={tap_model}", f"model_path_slide={slide_model}",
                           f"policy={policy}", f"label={label}"])
        if parent is not None:
            table = steps.run("report", report.run, "report",
                              [f"experiments=[{cfg.tracking.experiment}]", f"parent_run={parent.info.run_id}",
                               f"out={Path(str(cfg.workdir)) / 'report'}"])
        total = time.perf_counter() - began
        summary = _summary(results, steps.timings, total, task_of(cfg.task))
        if parent is not None:
            summary += "\n" + table.read_text()
        atomic_write_text(Path(str(cfg.workdir)) / "summary.md", summary)
        if parent is not None:
            import mlflow

            mlflow.log_text(summary, "summary.md")
            mlflow.log_metrics({f"seconds_{k}".replace("-", "_"): v for k, v in steps.timings.items()})
            mlflow.log_metrics({f"{m}_{k}": v for m, r in results.items() for k, v in r.items()})
            mlflow.log_metric("seconds_total", total)
    print(f"\n{summary}\n[touchlab reproduce] everything is in {cfg.workdir}")
    return results


def follow_experiments(patterns: list[str]) -> list[str]:
    """Experiment names in the config folders' ``experiment/`` matching the preset's glob patterns, in order."""
    names: list[str] = []
    for pattern in patterns:
        found = sorted({p.stem for root in conf_dirs() for p in (root / "experiment").glob(f"{pattern}.yaml")})
        names += [n for n in found if n not in names]
    return names


def _summary(results: dict[str, dict[str, float]], timings: dict[str, float], total: float, task: Task) -> str:
    def heading(target: Target) -> str:
        return f"{target.symbol} ({'°' if target.unit == 'deg' else target.unit})"

    def cell(metrics: dict[str, float], key: str, target: Target) -> str:
        return f"{metrics.get(key + target.key, float('nan')):.{3 if target.unit == 'mm' else 2}f}"

    title = ("## Edge perception on the test taps (paper: ~0.3 mm and ~2° in the central band)"
             if task.name == "edge_2d" else f"## Perception on the test taps, {task.describe()}")
    columns = [f"{prefix}MAE {heading(t)}" for prefix in ("", "central ") for t in task.targets]
    lines = [title, "", "| model | " + " | ".join(columns) + " |", "|---|" + "---|" * len(columns)]
    for model, m in results.items():
        cells = [cell(m, prefix, t) for prefix in ("mae_", "central_mae_") for t in task.targets]
        lines.append(f"| {model} | " + " | ".join(cells) + " |")
    lines += ["", "## Time per step", "", "| step | seconds |", "|---|---|"]
    lines += [f"| {label} | {seconds:.0f} |" for label, seconds in timings.items()]
    lines.append(f"| **total** | **{total:.0f}** |")
    return "\n".join(lines) + "\n"
