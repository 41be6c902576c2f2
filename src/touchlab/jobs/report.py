"""``touchlab report``: a Table 1 layout (follow runs) or a comparison table of any tracked runs."""
from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig

from touchlab.report import (comparison, figure_grid, find_runs, is_3d_row, policies_of, table1, table1_by_policy,
                             table3d, to_rows, write_tables)
from touchlab.files import atomic_write_text
from touchlab.schema import check_config
from touchlab.tracking import configure


def run(cfg: DictConfig) -> Path:
    check_config("report", cfg)
    uri = configure(cfg)
    runs = find_runs(list(cfg.experiments), cfg.get("parent_run"), cfg.get("job"), cfg.get("filter"))
    rows = to_rows(runs, list(cfg.group_by))
    if cfg.get("parent_run"):  # a parent's children ran in parallel, in any order: list them by name
        rows.sort(key=lambda row: row.label)
    out = Path(str(cfg.out))
    solid = [row for row in rows if is_3d_row(row)] if cfg.get("job") == "follow" else []
    rows = [row for row in rows if row not in solid] if solid else rows
    if solid:
        md3, csv3 = write_tables(*table3d(solid), out, "table3d", "3-D surface and edge following (Table 1's style; MAE: mean absolute true error from the target pose)")
        print(md3.read_text())
        print(f"[touchlab report] {len(solid)} 3-D follow runs -> {md3}, {csv3}")
        if not rows:
            grid = figure_grid(solid, str(cfg.figure_artifact), out) if cfg.get("figure_artifact") else None
            print(f"[touchlab report] figure grid: {grid}" if grid else "[touchlab report] no figure grid")
            return md3
    if cfg.get("job") == "follow":
        header, body = table1(rows)
        md, csv_path = write_tables(header, body, out, "table1",
                                    "Contour following (layout of the paper's Table 1)")
        if len(policies_of(rows)) > 1:
            side = write_tables(*table1_by_policy(rows), out, "table1_policies",
                                f"Contour following by policy ({', '.join(policies_of(rows))}), row by row")[0]
            atomic_write_text(md, md.read_text() + "\n" + side.read_text())
    else:
        header, body = comparison(rows, list(cfg.metrics))
        md, csv_path = write_tables(header, body, out, "comparison", "Comparison of tracked runs")
    grid = figure_grid(rows, str(cfg.figure_artifact), out) if cfg.get("figure_artifact") else None
    print(md.read_text())
    print(f"[touchlab report] {len(rows)} runs from {uri} -> {md}, {csv_path}" + (f", {grid}" if grid else ""))
    return md
