"""Tile the trajectory plots of chosen follow rows of one parent run, every policy's run of each row.

    python scripts/trajectory_grid.py --parent RUN_ID --row table1_slide_depth_m1 --row object_tap_banana \
        --out outputs/reports/some_rows

A row's runs are its label and the label with a policy suffix (``<row>-filtered``), as ``touchlab
reproduce`` names them; the figure is ``<out>/trajectories.png`` (``touchlab.report.figure_grid``).
"""
from __future__ import annotations

import argparse
from pathlib import Path

import mlflow

from touchlab.report import figure_grid, find_runs, to_rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--parent", required=True, help="the parent run (e.g. a reproduce's MLflow run id)")
    parser.add_argument("--row", action="append", required=True, help="a row label, in the figure's order")
    parser.add_argument("--experiment", default="reproduce")
    parser.add_argument("--tracking-uri", default="sqlite:///outputs/mlflow.db")
    parser.add_argument("--out", required=True)
    parser.add_argument("--columns", type=int, default=4)
    args = parser.parse_args()
    mlflow.set_tracking_uri(args.tracking_uri)

    def row_of(label: str) -> str:
        return next((row for row in args.row if label == row or label.startswith(f"{row}-")), "")

    rows = [r for r in to_rows(find_runs([args.experiment], args.parent, "follow", None), []) if row_of(r.label)]
    rows.sort(key=lambda r: (args.row.index(row_of(r.label)), r.label))
    path = figure_grid(rows, "trajectory.png", Path(args.out), columns=args.columns)
    print(f"[trajectory_grid] {len(rows)} runs of {len(args.row)} rows -> {path}")


if __name__ == "__main__":
    main()
