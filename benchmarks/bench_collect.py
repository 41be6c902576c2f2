"""Labelled taps per second of ``touchlab collect``: one image at a time, batched, and batched over workers.

Usage: .venv/bin/python benchmarks/bench_collect.py [--taps 512] [--repeats 3] [--batch 64] [--workers 2]
Each repeat runs the whole collect job in this process (default rig: disk, tactip_sim 128×128 with noise,
task edge_2d, 7 frames kept per tap; tracking and the preview off) into a temporary file, once per mode:
``batch=null`` (today's path), ``batch=B``, ``batch=B workers=W``, the modes' order rotated from repeat
to repeat so a change of the machine's load falls on all of them. Two rates per mode, medians of the
repeats: the job's own (taps over its tap loop, as it prints), and end to end (the whole ``collect.run``,
rig and worker start included); and taps per CPU second (this process and its workers, user + system),
the fairer figure on a shared, loaded machine. Tactile Gym's 10.6 labelled taps/s is the reference.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import platform
import re
import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from omegaconf import open_dict

import touchlab  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from touchlab.config import compose
from touchlab.jobs import collect

TACTILE_GYM_TAPS_PER_S = 10.6  # labelled taps/s of Tactile Gym's collection, measured beside touchlab (issue 26)
RATE = re.compile(r"in [0-9.]+ s \(([0-9.]+) taps/s\)")


def cpu_seconds() -> float:
    """User + system CPU seconds of this process and its finished children."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def run_once(path: Path, taps: int, overrides: list[str]) -> tuple[float, float, float]:
    """One collection of ``taps`` taps: the job's printed taps/s, end-to-end taps/s and taps per CPU second."""
    cfg = compose("collect", [f"taps={taps}", f"path={path}", "tracking.enabled=false", "preview_taps=0",
                              "overwrite=true", *overrides])
    with open_dict(cfg):
        del cfg["hydra"]
    printed = io.StringIO()
    began, began_cpu = time.perf_counter(), cpu_seconds()
    with contextlib.redirect_stdout(printed), contextlib.redirect_stderr(io.StringIO()):
        collect.run(cfg)
    wall, cpu = time.perf_counter() - began, cpu_seconds() - began_cpu
    job_rate = float(RATE.search(printed.getvalue()).group(1))
    return job_rate, taps / wall, taps / cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--taps", type=int, default=512, help="taps per collection")
    parser.add_argument("--repeats", type=int, default=3, help="timed collections per mode (median reported)")
    parser.add_argument("--batch", type=int, default=64, help="taps per batched call")
    parser.add_argument("--workers", type=int, default=2, help="worker processes of the parallel mode")
    args = parser.parse_args()
    modes = {"serial (batch=null)": [], f"batch={args.batch}": [f"batch={args.batch}"],
             f"batch={args.batch} workers={args.workers}": [f"batch={args.batch}", f"workers={args.workers}"]}
    print(f"machine: {platform.machine()}, {platform.processor() or platform.platform()}, "
          f"python {platform.python_version()}; {args.taps} taps x {args.repeats} repeats per mode", flush=True)
    rates: dict[str, list[tuple[float, float, float]]] = {name: [] for name in modes}
    names = list(modes)
    with tempfile.TemporaryDirectory() as folder, contextlib.chdir(folder):  # the job's run dir: the folder
        run_once(Path(folder) / "warm.h5", 8, [f"batch={args.batch}"])  # imports, sprites, caches
        for repeat in range(args.repeats):
            for name in names[repeat % len(names):] + names[:repeat % len(names)]:
                rates[name].append(run_once(Path(folder) / "bench.h5", args.taps, modes[name]))
                print(f"  repeat {repeat + 1} {name}: {rates[name][-1][0]:.1f} taps/s (job)", file=sys.stderr, flush=True)
    print(f"{'mode':<24}{'job taps/s':>11}{'min':>8}{'max':>8}{'end-to-end':>12}{'per CPU s':>11}{'x TG':>7}")
    for name, values in rates.items():
        job, end, cpu = (np.array(column) for column in zip(*values))
        print(f"{name:<24}{np.median(job):>11.1f}{job.min():>8.1f}{job.max():>8.1f}{np.median(end):>12.1f}"
              f"{np.median(cpu):>11.1f}{np.median(job) / TACTILE_GYM_TAPS_PER_S:>7.1f}")
    print(f"x TG: the job's median taps/s over Tactile Gym's {TACTILE_GYM_TAPS_PER_S} labelled taps/s")


if __name__ == "__main__":
    main()
