"""Whole ``touchlab reproduce`` runs of several presets back to back: wall time, accuracy, follows completed.

Each preset (default: ``paper``, the fast training recipe, then ``paper_2019``, the paper's own) runs as
``touchlab reproduce preset=P retrain=true`` in a fresh workdir under ``outputs/bench_recipes/``, one
after another on the same machine, so its collection, training, evaluation and follows are all timed.
From each run's ``results.json`` and ``report/table1.csv`` it prints one table row (total and training
seconds, the central-band errors of cnn_a and cnn_b, follows completed) and each preset's time as a
ratio of the first's. ``--out FILE`` also writes the table with the date, commit and machine.
``--tabulate`` runs nothing: it tables the presets' finished runs (their wall time is then the run's own
``seconds_total``, without the process start).

    .venv/bin/python benchmarks/bench_reproduce_recipes.py                      # ~35 min on 2 cores
    .venv/bin/python benchmarks/bench_reproduce_recipes.py --out docs/results/reproduce_recipes.md
    .venv/bin/python benchmarks/bench_reproduce_recipes.py --presets quick      # a few minutes
"""
from __future__ import annotations

import argparse
import csv
import datetime
import json
import os
import platform
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def touchlab_command() -> list[str]:
    """The ``touchlab`` of this interpreter's environment."""
    found = Path(sys.executable).with_name("touchlab")
    return [str(found)] if found.exists() else [sys.executable, "-m", "touchlab.cli"]


def run_preset(preset: str, workdir: Path, extra: list[str]) -> float:
    """One reproduce of ``preset`` in ``workdir`` (removed first); its wall seconds. Raises on failure."""
    shutil.rmtree(workdir, ignore_errors=True)
    command = [*touchlab_command(), "reproduce", f"preset={preset}", "retrain=true", f"workdir={workdir}", *extra]
    print(f"[bench_reproduce_recipes] {' '.join(command)}", flush=True)
    began = time.perf_counter()
    done = subprocess.run(command, cwd=ROOT)
    wall = time.perf_counter() - began
    if done.returncode != 0:
        raise SystemExit(f"reproduce preset={preset} exited {done.returncode}; see its output above")
    return wall


def row_of(preset: str, workdir: Path, wall: float) -> dict[str, object]:
    """The figures of one finished run, read from what it wrote."""
    results = json.loads((workdir / "results.json").read_text())
    with (workdir / "report" / "table1.csv").open() as fh:
        follows = list(csv.DictReader(fh))
    seconds = results["seconds"]
    models = results["models"]
    return {"preset": preset, "wall": wall, "total": results["seconds_total"],
            "train": sum(v for k, v in seconds.items() if k.startswith("train-")),
            "follow": seconds.get("follow-all-wall", float("nan")),
            "models": {m: (r.get("central_mae_r_mm", float("nan")), r.get("central_mae_theta_deg", float("nan")))
                       for m, r in models.items()},
            "completed": sum(f["completed"] == "yes" for f in follows), "follows": len(follows)}


def table(rows: list[dict[str, object]]) -> str:
    """Markdown: one row per preset, its wall time also as a ratio of the first preset's."""
    names = sorted({m for row in rows for m in row["models"] if m.startswith("cnn")})
    head = ["preset", "wall (min)", "× first", "training (s)", "follows (s)",
            *[f"{m} central r (mm) / θ (°)" for m in names], "follows completed"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    first = float(rows[0]["wall"])
    for row in rows:
        cells = [f"`{row['preset']}`", f"{float(row['wall']) / 60:.1f}", f"{float(row['wall']) / first:.2f}",
                 f"{float(row['train']):.0f}", f"{float(row['follow']):.0f}"]
        cells += [f"{row['models'][m][0]:.3f} / {row['models'][m][1]:.2f}" if m in row["models"] else "–"
                  for m in names]
        cells.append(f"{row['completed']} of {row['follows']}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def setup_line() -> str:
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                            text=True).stdout.strip() or "unknown"
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg()) if hasattr(os, "getloadavg") else "n/a"
    return (f"Measured {datetime.date.today().isoformat()} at commit `{commit}`: {os.cpu_count()} cores, "
            f"{platform.machine()}, Python {platform.python_version()}, load average at the end {load}.")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--presets", nargs="+", default=["paper", "paper_2019"])
    parser.add_argument("--out", type=Path, help="also write the table (with date, commit, machine) here")
    parser.add_argument("--tabulate", action="store_true", help="run nothing: table the presets' finished runs")
    parser.add_argument("overrides", nargs="*", help="extra reproduce overrides for every run")
    args = parser.parse_args()
    base = ROOT / "outputs" / "bench_recipes"
    rows = []
    for preset in args.presets:
        workdir = base / preset
        if args.tabulate:
            wall = json.loads((workdir / "results.json").read_text())["seconds_total"]
        else:
            wall = run_preset(preset, workdir, args.overrides)
        rows.append(row_of(preset, workdir, wall))
    text = table(rows)
    setup = setup_line()
    print(f"\n{text}\n{setup}")
    if args.out:
        command = "python benchmarks/bench_reproduce_recipes.py " + " ".join(
            ["--presets", *args.presets, *args.overrides])
        args.out.write_text(f"# `touchlab reproduce`: presets back to back\n\n{setup}\nCommand: `{command}`; "
                            f"each run's summary is in `outputs/bench_recipes/<preset>/summary.md`.\n\n{text}")
        print(f"[bench_reproduce_recipes] wrote {args.out}")


if __name__ == "__main__":
    main()
