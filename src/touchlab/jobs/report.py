"""``touchlab report``: a Table 1 layout (follow runs) or a comparison table of any tracked runs."""
from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig

from touchlab.report import comparison, figure_grid, find_runs, table1, to_rows, write_tables
from touchlab.tracking import configure


def run(cfg: DictConfig) -> Path:
    uri = configure(cfg)
    runs = find_runs(list(cfg.experiments), cfg.get("parent_run"), cfg.get("job"), cfg.get("filter"))
    rows = to_rows(runs, list(cfg.group_by))
    out = Path(str(cfg.out))
    if cfg.get("job") == "follow":
        header, body = table1(rows)
        md, csv_path = write_tables(header, body, out, "table1",
                                    "Contour following (layout of the paper's Table 1)")
    else:
        header, body = comparison(rows, list(cfg.metrics))
        md, csv_path = write_tables(header, body, out, "comparison", "Comparison of tracked runs")
    grid = figure_grid(rows, str(cfg.figure_artifact), out) if cfg.get("figure_artifact") else None
    print(md.read_text())
    print(f"[touchlab report] {len(rows)} runs from {uri} -> {md}, {csv_path}" + (f", {grid}" if grid else ""))
    return md
