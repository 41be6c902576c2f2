"""``touchlab reproduce``: the paper's protocol as one parent MLflow run with a child run per step.

Steps: collect the training and test taps on the disk's 12 o'clock edge, train each model, evaluate
each on the test taps, follow contours for every Table 1 row and object run (tapping with cnn_a,
sliding with cnn_b), then report. Collect, train and evaluate get the job's ``task`` (edge_2d, the
paper's, by default). Each step is the ordinary job (``collect``, ``train``,
``evaluate``, ``follow``, ``report``) composed from its own config plus the preset's overrides,
writing into its own folder under ``workdir``.

The follows do not depend on each other: they run through the follow job's Hydra launcher
(:mod:`touchlab.launch`; joblib, ``follow_jobs`` at a time, ``auto`` = one per core), each still a
child run of the parent; one that fails is listed at the end without losing the others. A re-run
with the same ``workdir`` reuses each collected dataset, the ranges' union and each trained model
whose request is the one it was made from (:mod:`touchlab.step_cache`: the step's resolved config
and the digests of its input files, recorded beside the output), and says so; a changed request
makes the output again and says what changed. ``retrain=true`` trains again.
"""
from __future__ import annotations

import json
import math
import time
from pathlib import Path

from hydra import compose
from omegaconf import DictConfig

from touchlab import step_cache
from touchlab.config_dirs import experiments_matching
from touchlab.dataset_union import union
from touchlab.errors import TouchlabError
from touchlab.files import atomic_write_text
from touchlab.jobs import evaluate, follow, report
from touchlab.schema import check_config
from touchlab.task import Target, Task, task_of
from touchlab.jobs.steps import Steps, step_seed
from touchlab.tracking import tracked_run


def run(cfg: DictConfig) -> dict[str, dict[str, float]]:
    """The preset's protocol (collect, train, evaluate, follow, report), or only its follows and the report when
    the preset names its own ``perception`` (:func:`follow_only`)."""
    check_config("reproduce", cfg)
    preset = cfg.preset
    if preset.get("perception") is not None:
        return follow_only(cfg)
    datasets = Path(str(cfg.workdir)) / "datasets"
    models = list(preset.models)
    train_settings = [f"{key}={value}" for key, value in preset.train.items()]
    experiments = experiments_matching(list(preset.follow))
    ranges = [str(r) for r in preset.get("range_collections", [])]
    range_task = preset.get("range_task") or None
    policies = [str(p) for p in preset.get("policies", ["servo"])]
    stack_follow = [str(o) for o in preset.get("stack_follow", [])]
    stack_slide = [str(o) for o in preset.get("stack_slide", [])]
    sliding = {name for name in experiments if experiment_motion(name) == "slide"} if stack_slide else set()
    members = int(preset.get("ensemble", 1)) if ranges else 0
    steps = Steps(cfg, total=2 + len(ranges) + 2 * len(models) + len(models) * members
                  + len(experiments) * len(policies) + 1)
    results: dict[str, dict[str, float]] = {}
    model_paths: dict[str, Path] = {}
    began = time.perf_counter()
    with tracked_run(cfg, "reproduce", run_name=f"reproduce-{preset.name}") as parent:
        for name, taps in (("train", preset.train_taps), ("test", preset.test_taps)):
            steps.collect(f"collect-{name}", [f"dataset={name}", f"taps={taps}",
                                              f"seed={step_seed(cfg.seed, f'collect-{name}')}", f"datasets_dir={datasets}"])
        for k, overrides in enumerate(ranges):
            steps.collect(f"collect-range{k}",
                          [f"dataset=range{k}", f"taps={preset.range_taps or preset.train_taps}",
                           f"seed={step_seed(cfg.seed, f'collect-range{k}')}", f"datasets_dir={datasets}",
                           *overrides.split()], task=range_task)
        ranges_name = ranges_training_set(datasets, len(ranges), bool(preset.get("range_with_train", True))) \
            if ranges else None
        with evaluate.sharing_test_sets():  # the test taps are read once for all the models
            for model in models:
                model_paths[model] = steps.train(f"train-{model}", [f"model={model}", f"datasets_dir={datasets}",
                                                                    "dataset=train", *train_settings,
                                                                    f"seed={step_seed(cfg.seed, f'train-{model}')}"])
                results[model] = steps.run(f"evaluate-{model}", evaluate.run, "evaluate",
                                           [f"model_path={model_paths[model]}", f"datasets_dir={datasets}",
                                            "dataset=test", f"label=evaluate-{model}"])
        range_paths = {model: [steps.train(f"train-{model}-ranges{m}",
                                           [f"model={model}", f"datasets_dir={datasets}", f"dataset={ranges_name}",
                                            f"seed={step_seed(cfg.seed, f'train-{model}-ranges{m}')}",
                                            *train_settings], task=range_task)
                               for m in range(members)]
                       for model in models} if ranges else {}
        follows: list[tuple[str, list[str]]] = []
        for policy in policies:
            # servo follows with the paper's training; any other policy with the ranges' (an ensemble if several)
            chosen = {m: model_paths[m] for m in models} if policy == "servo" or not ranges else \
                {m: (f"[{','.join(map(str, p))}]" if len(p) > 1 else p[0]) for m, p in range_paths.items()}
            tap_model = chosen.get(str(preset.tap_model))
            slide_model = chosen.get(str(preset.slide_model), tap_model)
            for name in experiments:
                label = name if policy == "servo" else f"{name}-{policy}"
                follows.append((label, [f"+experiment={name}", f"model_path_tap={tap_model}",
                                        f"model_path_slide={slide_model}", f"policy={policy}", f"label={label}",
                                        f"seed={step_seed(cfg.seed, f'follow-{name}')}",  # every policy, the same noise
                                        *stack_overrides(policy, name in sliding, stack_follow, stack_slide)]))
        steps.launch("follow", follow.run, follows, None if parent is None else parent.info.run_id)
        if parent is not None:
            table = steps.run("report", report.run, "report",
                              [f"experiments=[{cfg.tracking.experiment}]", f"parent_run={parent.info.run_id}",
                               f"out={Path(str(cfg.workdir)) / 'report'}"])
        total = time.perf_counter() - began
        summary = _summary(results, steps.timings, total, task_of(cfg.task))
        if parent is not None:
            summary += "\n" + table.read_text()
        atomic_write_text(Path(str(cfg.workdir)) / "summary.md", summary)
        atomic_write_text(Path(str(cfg.workdir)) / "results.json",  # the same figures for scripts
                          json.dumps({"preset": str(preset.name), "seconds_total": total, "seconds": steps.timings,
                                      "models": results, "failed": sorted(steps.failed)}, indent=1) + "\n")
        if parent is not None:
            import mlflow

            mlflow.log_text(summary, "summary.md")
            mlflow.log_metrics({f"seconds_{k}".replace("-", "_"): v for k, v in steps.timings.items()
                                if not math.isnan(v)})
            mlflow.log_metrics({f"{m}_{k}": v for m, r in results.items() for k, v in r.items()})
            mlflow.log_metric("seconds_total", total)
        raise_if_follows_failed(steps.failed, len(follows))
    print(f"\n{summary}\n[touchlab reproduce] everything is in {cfg.workdir}")
    return results


def raise_if_follows_failed(failed: dict[str, str], follows: int) -> None:
    """Fail the reproduction, naming each failed follow run (``label: error``) of ``follows``, when any failed."""
    if failed:
        raise TouchlabError(f"{len(failed)} of {follows} follow runs failed (the others are in the "
                            f"report): " + "; ".join(f"{label}: {error}" for label, error in failed.items()))


def stack_overrides(policy: str, slides: bool, stack_follow: list[str], stack_slide: list[str]) -> list[str]:
    """The preset's extra overrides of one follow: none for the paper's ``servo``; ``stack_follow`` for any other
    policy, then ``stack_slide`` when the experiment ``slides``."""
    if policy == "servo":
        return []
    return [*stack_follow, *(stack_slide if slides else [])]


def experiment_motion(name: str) -> str:
    """The motion option (``tap``, ``slide``, ...) the follow experiment ``name`` composes with."""
    return str(compose("follow", overrides=[f"+experiment={name}"]).motion.name)


def follow_only(cfg: DictConfig) -> dict[str, dict[str, float]]:
    """A preset with its own ``perception`` (``preset=surface``: the 3-D surface and edge follows with the oracle):
    every experiment of ``preset.follow`` on every robot of ``preset.robots``, each a child run, then the report's
    tables (the 3-D table for 3-D follows); nothing is collected or trained. Returns each follow's metrics."""
    preset = cfg.preset
    experiments = experiments_matching(list(preset.follow))
    robots = [str(r) for r in preset.robots]
    steps = Steps(cfg, total=len(experiments) * len(robots) + 1)
    began = time.perf_counter()
    with tracked_run(cfg, "reproduce", run_name=f"reproduce-{preset.name}") as parent:
        follows = [(f"{name}-{robot}", [f"+experiment={name}", f"perception={preset.perception}", f"robot={robot}",
                                        f"label={name}-{robot}", f"seed={step_seed(cfg.seed, f'follow-{name}')}"])
                   for name in experiments for robot in robots]
        outcomes = steps.launch("follow", follow.run, follows, None if parent is None else parent.info.run_id)
        lines = [f"# reproduce preset={preset.name}: {len(follows)} follows with perception={preset.perception} "
                 f"on robot={', '.join(robots)}", "", "| step | seconds |", "|---|---|"]
        lines += [f"| {label} | {'failed' if math.isnan(s) else f'{s:.0f}'} |" for label, s in steps.timings.items()]
        if parent is not None:
            table = steps.run("report", report.run, "report",
                              [f"experiments=[{cfg.tracking.experiment}]", f"parent_run={parent.info.run_id}",
                               f"out={Path(str(cfg.workdir)) / 'report'}"])
            lines += ["", table.read_text()]
        total = time.perf_counter() - began
        summary = "\n".join(lines).replace("| step | seconds |", f"| step ({total:.0f} s in all) | seconds |") + "\n"
        atomic_write_text(Path(str(cfg.workdir)) / "summary.md", summary)
        results = {o.label: o.result for o in outcomes if o.error is None and isinstance(o.result, dict)}
        atomic_write_text(Path(str(cfg.workdir)) / "results.json",
                          json.dumps({"preset": str(preset.name), "seconds_total": total, "seconds": steps.timings,
                                      "follows": results, "failed": sorted(steps.failed)}, indent=1) + "\n")
        if parent is not None:
            import mlflow

            mlflow.log_text(summary, "summary.md")
            mlflow.log_metric("seconds_total", total)
        raise_if_follows_failed(steps.failed, len(follows))
    print(f"\n{summary}\n[touchlab reproduce] everything is in {cfg.workdir}")
    return results


def ranges_training_set(datasets: Path, collections: int, with_train: bool) -> str:
    """The dataset name the ranges' models train on: the one range collection, else ``ranges``, the union
    of the collections (after ``train.h5`` when ``with_train``), written again whenever a source changed."""
    sources = [datasets / "train.h5"] * with_train + [datasets / f"range{k}.h5" for k in range(collections)]
    if len(sources) == 1:
        return sources[0].stem
    output = datasets / "ranges.h5"
    wanted = step_cache.request({"union_of": [str(s) for s in sources]}, inputs=sources)
    cached = step_cache.verdict(output, wanted)
    if cached.reuse:
        print(f"[touchlab reproduce] reusing {output} ({cached.reason})", flush=True)
        return output.stem
    print(f"[touchlab reproduce] writing {output}, the union of {', '.join(s.name for s in sources)}"
          + (f" ({cached.reason})" if cached.reason else ""), flush=True)
    output.unlink(missing_ok=True)
    step_cache.begin(output, wanted)
    union(sources, output)
    step_cache.finish(output, wanted)
    return output.stem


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
    lines += [f"| {label} | {'failed' if math.isnan(seconds) else f'{seconds:.0f}'} |" for label, seconds in timings.items()]
    lines.append(f"| **total** | **{total:.0f}** |")
    return "\n".join(lines) + "\n"
