"""Sweep scaling: the same 4 follow jobs as a Hydra multirun with 1 and with 2 joblib workers.

Each sweep is the real command (``touchlab follow -m ...``, oracle perception so no model is
needed, one torch thread per job) against its own local MLflow store in a temp folder, timed from
launch to exit; the speed-up is the 1-worker wall time over the 2-worker one (target ≥ 1.7× on
2 cores). With ``--repeats N`` the two sweeps alternate N times and the median pair's ratio is
reported. Every sweep must end with 4 FINISHED child runs, or the timing is not reported.

The store exists before the timed sweep (made untimed, as a lab's store is after its first run);
``--fresh-store`` times the very first sweep instead, which also creates MLflow's tables (~1.4 s).

    .venv/bin/python benchmarks/bench_sweep.py
    .venv/bin/python benchmarks/bench_sweep.py --steps 300 --repeats 3 --fresh-store
"""
from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import mlflow

from touchlab.tracking import ensure_experiment

TOUCHLAB = str(Path(sys.executable).with_name("touchlab"))
TARGET = 1.7


def time_sweep(workers: int, steps: int, fresh_store: bool) -> tuple[float, float, float]:
    """A 4-job follow sweep with ``workers`` joblib workers: (wall s, s until the first job started,
    s from the first job's start to the last one's end); checks its 4 child runs."""
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, TOUCHLAB_OUTPUTS=tmp)
        env.pop("MLFLOW_TRACKING_URI", None)
        if not fresh_store:
            ensure_experiment("follow", f"sqlite:///{tmp}/mlflow.db")
        args = [TOUCHLAB, "follow", "-m", "perception=oracle", "object=spiral", "policy.step_mm=1",
                "r_init_mm=-2,-1,1,2", f"max_steps={steps}",
                f"hydra.launcher.n_jobs={workers}"]
        began, epoch = time.perf_counter(), time.time()
        proc = subprocess.run(args, env=env, capture_output=True, text=True)
        seconds = time.perf_counter() - began
        if proc.returncode != 0:
            raise SystemExit(f"sweep with {workers} workers failed:\n{proc.stderr[-2000:]}")
        mlflow.set_tracking_uri(f"sqlite:///{tmp}/mlflow.db")
        children = [r for r in mlflow.search_runs(experiment_names=["follow"], output_format="list")
                    if "mlflow.parentRunId" in r.data.tags]
        finished = sum(r.info.status == "FINISHED" for r in children)
        if len(children) != 4 or finished != 4:
            raise SystemExit(f"sweep with {workers} workers: {len(children)} child runs, {finished} FINISHED")
        first = min(r.info.start_time for r in children) / 1e3
        last = max(r.info.end_time for r in children) / 1e3
    return seconds, first - epoch, last - first


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=650, help="follow steps per job (1 mm steps: the spiral ends after ~660)")
    parser.add_argument("--repeats", type=int, default=1,
                        help="1-worker / 2-worker sweep pairs, run alternately; the speed-up is the median pair's")
    parser.add_argument("--fresh-store", action="store_true", help="time each sweep against a new MLflow store")
    args = parser.parse_args()
    runs = {1: [], 2: []}
    for _ in range(args.repeats):  # 1 and 2 workers alternate, so a drift in the shared host hits both alike
        for workers in (1, 2):
            runs[workers].append(time_sweep(workers, args.steps, args.fresh_store))
    ratios = [one[0] / two[0] for one, two in zip(runs[1], runs[2])]
    times, starts, jobs, tails = {}, {}, {}, {}
    for workers, sweeps in runs.items():
        times[workers] = statistics.median(r[0] for r in sweeps)
        starts[workers] = statistics.median(r[1] for r in sweeps)
        jobs[workers] = statistics.median(r[2] for r in sweeps)
        tails[workers] = statistics.median(r[0] - r[1] - r[2] for r in sweeps)
    speedup = statistics.median(ratios)
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    store = "a new MLflow store per sweep" if args.fresh_store else "an existing MLflow store"
    print(f"4 follow jobs x {args.steps} steps (oracle, spiral, 1 mm steps), {store}, median of {args.repeats}:")
    for w in (1, 2):
        print(f"  {w} worker{'s' if w > 1 else ' '}: {times[w]:6.1f} s  (first job starts at {starts[w]:4.1f} s; "
              f"jobs {jobs[w]:5.1f} s; after the last job {tails[w]:4.1f} s)")
    spread = f" (pairs: {', '.join(f'{r:.2f}x' for r in ratios)})" if len(ratios) > 1 else ""
    print(f"  speed-up : {speedup:.2f}x{spread} (target >= {TARGET}x) {'OK' if speedup >= TARGET else 'BELOW TARGET'}; "
          f"the jobs alone: {jobs[1] / jobs[2]:.2f}x")
    print("  (1 worker runs the jobs inside the launching process; 2 workers are new processes that import")
    print("   MLflow, MuJoCo, SciPy and Matplotlib first, which is the later start of the first job)")


if __name__ == "__main__":
    main()
