"""The steps of a multi-step job (``reproduce``, ``transfer``): each an ordinary job composed from its own
config plus the step's overrides, in its own folder under ``workdir``, timed and numbered as it
prints; a collect or train step whose request (resolved config and input digests,
:mod:`touchlab.step_cache`) is unchanged since it made its output is reused instead of run again.
"""
from __future__ import annotations

import hashlib
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hydra import compose
from omegaconf import DictConfig

from touchlab import step_cache
from touchlab.jobs import collect, train
from touchlab.launch import Outcome, launch_runs
from touchlab.parallel import resolve_jobs
from touchlab.tracking import step_dir


def training_inputs(cfg: DictConfig) -> list[Path]:
    """The files a training's result depends on: its dataset and, when it starts from one, the local model file
    of ``init_from`` (a fine-tuning whose starting model was trained again is not the same request)."""
    inputs = [train.training_path(cfg)]
    start = cfg.get("init_from")
    if start and Path(str(start)).is_file():
        inputs.append(Path(str(start)))
    return inputs


class Steps:
    """Runs and times the protocol's steps, printing progress (step k of n) as it goes."""

    def __init__(self, cfg: DictConfig, total: int, job: str = "reproduce") -> None:
        self.cfg, self.total, self.done = cfg, total, 0
        self.prefix = f"[touchlab {job}]"
        self.timings: dict[str, float] = {}
        self.workdir = Path(str(cfg.workdir))
        self.failed: dict[str, str] = {}

    def overrides(self, job_name: str, overrides: list[str], task: str | None = None) -> list[str]:
        """Every override of one step: the store, the outputs, the task (``task``, else the job's), the device,
        the job-wide ``overrides`` (not for the report, which reads runs back and has none of their keys)
        and the step's own."""
        common = [f"tracking.uri={self.cfg.tracking.uri}", f"paths.outputs={self.cfg.paths.outputs}"]
        if job_name in ("collect", "train", "evaluate"):
            common.append(f"task={task or self.cfg.task.name}")
        if job_name == "train":
            common.append(f"deterministic={str(bool(self.cfg.get('deterministic', True))).lower()}")
            device = str(self.cfg.get("device", "auto"))
            accelerator = "auto" if device == "auto" else "cpu" if device == "cpu" else "gpu"
            common += [f"precision={self.cfg.get('precision', 32)}", f"accelerator={accelerator}"]
        if job_name in ("evaluate", "follow"):
            common += [f"device={self.cfg.get('device', 'auto')}", f"precision={self.cfg.get('precision', 32)}"]
        extra = [] if job_name == "report" else list(self.cfg.overrides)
        return common + extra + overrides

    def run(self, label: str, job: Callable[[DictConfig], Any], job_name: str, overrides: list[str],
            sub_cfg: DictConfig | None = None, task: str | None = None, why: str = "") -> Any:
        """Step ``label``: ``job`` on its config (``sub_cfg`` if the caller composed it already); ``why`` it
        runs again, if it made its output before."""
        self.done += 1
        print(f"\n{self.prefix} step {self.done}/{self.total}: {label}" + (f" ({why})" if why else ""),
              flush=True)
        if sub_cfg is None:
            sub_cfg = compose(job_name, overrides=self.overrides(job_name, overrides, task))
        began = time.perf_counter()
        with step_dir(self.workdir / "steps" / label):
            result = job(sub_cfg)
        self.timings[label] = time.perf_counter() - began
        return result

    def collect(self, label: str, overrides: list[str], task: str | None = None) -> Path:
        """The dataset of collect step ``label``: reused when its request is the one it was collected with,
        continued when that collection was left incomplete, else collected again (``overwrite``)."""
        sub_cfg = compose("collect", overrides=self.overrides("collect", overrides, task))
        output = collect.dataset_path(sub_cfg)
        wanted = collect_request(sub_cfg)
        cached = step_cache.verdict(output, wanted)
        if cached.reuse:
            return self._reused(label, output, cached.reason)
        if output.exists() and not cached.resume:
            sub_cfg.overwrite = True
        step_cache.begin(output, wanted)
        path = self.run(label, collect.run, "collect", overrides, sub_cfg,
                        why=_rerun_reason(cached, "collecting it again", resumed="continuing it"))
        step_cache.finish(output, wanted)
        return path

    def train(self, label: str, overrides: list[str], task: str | None = None) -> Path:
        """The trained model.pt of step ``label``: reused when its request (training config, dataset and the
        model it starts from) is the one it was trained from, else trained."""
        return self.made(label, train.run, "train", overrides, MODEL, training_inputs, task)

    def made(self, label: str, job: Callable[[DictConfig], Any], job_name: str, overrides: list[str], output_name: str,
             inputs: Callable[[DictConfig], list[Path]], task: str | None = None) -> Path:
        """The file ``output_name`` that ``job`` writes in step ``label``'s folder: reused when its request
        (the step's config and the digests of its ``inputs``) is the one it was made from, else made."""
        sub_cfg = compose(job_name, overrides=self.overrides(job_name, overrides, task))
        output = self.workdir / "steps" / label / output_name
        wanted = step_cache.request(sub_cfg, inputs=inputs(sub_cfg))
        cached = step_cache.verdict(output, wanted)
        if cached.reuse and not self.cfg.get("retrain", False):
            return self._reused(label, output, f"{cached.reason}; retrain=true makes it again")
        step_cache.begin(output, wanted)
        why = "retrain=true" if cached.reuse else _rerun_reason(cached, "making it again", resumed="making it again")
        self.run(label, job, job_name, overrides, sub_cfg, why=why)
        step_cache.finish(output, wanted)
        return output

    def _reused(self, label: str, output: Path, reason: str) -> Path:
        """Count step ``label`` done without running it, saying why its ``output`` is reused."""
        self.done += 1
        self.timings[label] = 0.0
        print(f"\n{self.prefix} step {self.done}/{self.total}: {label}: reusing {output} ({reason})", flush=True)
        return output

    def launch(self, job_name: str, job: Callable[[DictConfig], Any], runs: list[tuple[str, list[str]]],
               parent_run_id: str | None) -> list[Outcome]:
        """``runs`` ((label, overrides) of ``job_name``, whose ``run`` is ``job``) through the job's Hydra launcher,
        ``follow_jobs`` at a time."""
        n_jobs = resolve_jobs(self.cfg.get("follow_jobs", "auto"), len(runs))
        first = self.done + 1
        self.done += len(runs)
        print(f"\n{self.prefix} steps {first}-{self.done}/{self.total}: {len(runs)} {job_name} runs, "
              f"{n_jobs} at a time: {', '.join(label for label, _ in runs)}", flush=True)
        experiment = [f"tracking.experiment={self.cfg.tracking.experiment}"]
        began = time.perf_counter()
        outcomes = launch_runs(job_name, job, [(label, experiment + self.overrides(job_name, o)) for label, o in runs],
                               self.workdir / "steps", n_jobs, parent_run_id)
        wall = time.perf_counter() - began
        for outcome in outcomes:
            self.timings[outcome.label] = outcome.seconds
            if outcome.error is not None:
                self.failed[outcome.label] = outcome.error
        self.timings[f"{job_name}-all-wall"] = wall
        print(f"{self.prefix} {len(runs)} {job_name} runs in {wall:.0f} s with {n_jobs} jobs "
              f"({sum(o.seconds for o in outcomes if o.error is None):.0f} s of runs)"
              + (f"; failed: {', '.join(self.failed)}" if self.failed else ""), flush=True)
        return outcomes


MODEL = "model.pt"
COLLECT_UNTRACKED = ("resume", "overwrite", "preview_taps", "workers")  # collect keys that do not change the dataset


def collect_request(cfg: DictConfig) -> dict:
    """A collect step's request: its config less the keys that do not change the dataset, and less ``batch`` when
    null (the one-image path, what a request recorded before the key existed was made with)."""
    default_renderer = ("batch",) if cfg.get("batch") is None else ()
    return step_cache.request(cfg, ignore=COLLECT_UNTRACKED + default_renderer)


def _rerun_reason(cached: step_cache.Verdict, again: str, resumed: str) -> str:
    """Why a step runs although it made its output before ("" when there is none): the cache's reason and
    what the step does about it (``again``, or ``resumed`` when it continues its incomplete output)."""
    return f"{cached.reason}: {resumed if cached.resume else again}" if cached.reason else ""


def step_seed(seed: int, step: str) -> int:
    """Step ``step``'s seed, derived from the run's one ``seed``: its own stream per step (no two steps, or two
    runs' seeds, share draws the way ``seed + k`` would), the same for the same ``seed``."""
    return int.from_bytes(hashlib.sha256(f"{int(seed)}/{step}".encode()).digest()[:4], "big") >> 1
