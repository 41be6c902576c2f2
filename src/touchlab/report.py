"""Reading tracked runs back from MLflow and laying them out as tables and figure grids."""
from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass, field
from fnmatch import fnmatchcase
from pathlib import Path

import numpy as np

from touchlab.errors import TouchlabError
from touchlab.files import atomic_open, atomic_write_text, save_figure


_PER_FRAME = re.compile(r"_frame\d+$")


@dataclass
class RunRow:
    """One run as a table row: its label, the params it was grouped by, its metrics and tags."""

    run_id: str
    label: str
    params: dict[str, str]
    metrics: dict[str, float]
    tags: dict[str, str] = field(default_factory=dict)


def find_runs(experiments: list[str], parent_run: str | None = None, job: str | None = None,
              extra_filter: str | None = None) -> list:
    """Finished and failed runs of ``experiments`` (children of ``parent_run`` if given), oldest first."""
    import mlflow

    clauses = []
    if parent_run:
        clauses.append(f"tags.mlflow.parentRunId = '{parent_run}'")
    if job:
        clauses.append(f"tags.`touchlab.job` = '{job}'")
    if extra_filter:
        clauses.append(str(extra_filter))
    known = [e for e in experiments if mlflow.get_experiment_by_name(e) is not None]
    if not known:
        raise TouchlabError(f"no MLflow experiment named {', '.join(experiments)} in {mlflow.get_tracking_uri()}; "
                            "run some jobs first or set experiments=[NAME] and tracking.uri")
    runs = mlflow.search_runs(experiment_names=known, filter_string=" and ".join(clauses),
                              output_format="list", order_by=["attributes.start_time ASC"])
    return [r for r in runs if r.info.status != "RUNNING"]


def to_rows(runs: list, group_by: list[str]) -> list[RunRow]:
    """Label each run by the first ``group_by`` param it has (else its run name)."""
    rows = []
    for run in runs:
        params = dict(run.data.params)
        label = next((params[k] for k in group_by if k in params), run.info.run_name or run.info.run_id[:8])
        rows.append(RunRow(run.info.run_id, str(label), params, dict(run.data.metrics), dict(run.data.tags)))
    return rows


def _fmt(value: float | None, digits: int = 2) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    return f"{value:.{digits}f}"


def ours(row: RunRow, with_reason: bool = True) -> str:
    """The paper's Table 1 cell for our run: 'r mm, θ°' (a 3-D run: its depth and tilt errors) or 'fail (reason)'."""
    m = row.metrics
    if m.get("completed", 0.0) < 0.5:
        reason = row.tags.get("failure_reason") or row.tags.get("touchlab.failure_reason") or ""
        return f"fail{f' ({reason})' if reason and with_reason else ''}"
    if is_3d_row(row):
        return f"depth {m.get('mae_depth_mm', float('nan')):.2f} mm, tilt {m.get('mae_tilt_deg', float('nan')):.1f}°"
    return f"{m.get('mae_r_mm', float('nan')):.1f} mm, {m.get('mae_theta_deg', float('nan')):.0f}°"


def table1(rows: list[RunRow]) -> tuple[list[str], list[list[str]]]:
    """Table 1 layout: experiment, variation, the paper's probabilistic and deep-CNN cells, ours, completion."""
    header = ["experiment", "variation", "paper: probabilistic", "paper: deep CNN", "ours", "completed", "steps"]
    body = []
    for row in rows:
        p = row.params
        body.append([
            p.get("row.experiment", p.get("motion.name", "")), p.get("row.variation", row.label),
            p.get("paper.probabilistic", "–"), p.get("paper.cnn", "–"), ours(row),
            "yes" if row.metrics.get("completed", 0) >= 0.5 else "no", _fmt(row.metrics.get("steps"), 0),
        ])
    return header, body


def expand_metrics(rows: list[RunRow], metrics: list[str]) -> list[str]:
    """Metric names with glob patterns (``central_mae_*``) replaced by every matching metric the runs have,
    sorted: a comparison of runs of any task shows each of its targets. A pattern matches evaluate's
    per-frame metrics (``central_mae_r_mm_frame3``) only if it says ``frame``."""
    present = sorted({name for row in rows for name in row.metrics})
    names: list[str] = []
    for metric in metrics:
        matches = [m for m in present if fnmatchcase(m, metric) and ("frame" in metric or not _PER_FRAME.search(m))] \
            if any(c in metric for c in "*?[") else [metric]
        names += [m for m in matches if m not in names]
    return names


def comparison(rows: list[RunRow], metrics: list[str]) -> tuple[list[str], list[list[str]]]:
    """Mean (and count) of each metric per label: compares any runs (sensor variants, models, ...);
    ``metrics`` may hold glob patterns (:func:`expand_metrics`)."""
    metrics = expand_metrics(rows, metrics)
    labels = list(dict.fromkeys(r.label for r in rows))
    header = ["group", "runs", *metrics]
    body = []
    for label in labels:
        group = [r for r in rows if r.label == label]
        cells = []
        for metric in metrics:
            values = [r.metrics[metric] for r in group if metric in r.metrics]
            cells.append(_fmt(float(np.mean(values)), 3) if values else "–")
        body.append([label, str(len(group)), *cells])
    return header, body


def write_tables(header: list[str], body: list[list[str]], out: Path, stem: str, title: str) -> tuple[Path, Path]:
    """The same table as Markdown and CSV."""
    out.mkdir(parents=True, exist_ok=True)
    md, csv_path = out / f"{stem}.md", out / f"{stem}.csv"
    lines = [f"# {title}", "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cells) + " |" for cells in body]
    atomic_write_text(md, "\n".join(lines) + "\n")
    with atomic_open(csv_path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(header)
        writer.writerows(body)
    return md, csv_path


def figure_grid(rows: list[RunRow], artifact: str, out: Path, columns: int = 4) -> Path | None:
    """Tile each run's ``artifact`` image (e.g. its trajectory plot) into one PNG, titled by label."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import mlflow

    images = []
    for row in rows:
        try:
            local = mlflow.artifacts.download_artifacts(run_id=row.run_id, artifact_path=artifact,
                                                        dst_path=str(out / "artifacts" / row.run_id))
        except Exception:  # a run without the image (e.g. killed early) is left out of the grid
            continue
        images.append((row, plt.imread(local)))
    if not images:
        return None
    n_rows = math.ceil(len(images) / columns)
    fig, axes = plt.subplots(n_rows, columns, figsize=(4 * columns, 4 * n_rows), squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for ax, (row, image) in zip(axes.flat, images):
        ax.imshow(image)
        ax.set_title(f"{row.label}: {ours(row, with_reason=False)}", fontsize=9)
    path = out / "trajectories.png"
    save_figure(fig, path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def _policy_cell(row: RunRow) -> str:
    """A policy's cell: 'r mm, θ°' plus '|r − r0|' where the set-point is not zero, or 'fail at step N'."""
    m = row.metrics
    if m.get("completed", 0.0) < 0.5:
        return f"fail ({_fmt(m.get('progress_mm'), 0)} of {_fmt(m.get('contour_length_mm'), 0)} mm)"
    cell = f"{m.get('mae_r_mm', float('nan')):.1f} mm, {m.get('mae_theta_deg', float('nan')):.0f}°"
    setpoint = m.get("setpoint_r_mm", row.params.get("policy.setpoint_r_mm", 0))  # the param: runs before the metric
    if abs(float(setpoint or 0)) > 0:
        cell += f"; \\|r − r0\\| {m.get('mae_r_from_setpoint_mm', float('nan')):.1f} mm"
    return cell


def policies_of(rows: list[RunRow]) -> list[str]:
    """The follow policies (``policy.name``) of ``rows``, in order of first appearance."""
    return list(dict.fromkeys(r.params.get("policy.name", "servo") for r in rows))


def paper_r_mm(cell: str) -> float | None:
    """The radial error (mm) of a paper cell such as ``'1 mm, 18°'``; None for a cell without one."""
    found = re.match(r"\s*([0-9.]+)\s*mm\b", str(cell))
    return float(found.group(1)) if found else None


def within_paper_r(row: RunRow) -> str:
    """'yes' when the run completed with mean |r − r0| at or below the paper's deep-CNN r, compared at the
    paper's precision (whole mm: ours rounded half up), 'no' otherwise; '–' for a row without a paper r."""
    paper = paper_r_mm(row.params.get("paper.cnn", ""))
    if paper is None:
        return "–"
    error = row.metrics.get("mae_r_from_setpoint_mm", row.metrics.get("mae_r_mm", float("nan")))
    done = row.metrics.get("completed", 0.0) >= 0.5
    return "yes" if done and math.floor(float(error) + 0.5) <= paper else "no"


def table1_by_policy(rows: list[RunRow]) -> tuple[list[str], list[list[str]]]:
    """Table 1 with one column per policy side by side (the paper's numbers first), one line per row label;
    a policy's latest run of a row counts. ``<policy>: r ≤ paper`` is :func:`within_paper_r`."""
    policies = policies_of(rows)
    header = ["experiment", "variation", "paper: probabilistic", "paper: deep CNN", *policies,
              *[f"{p}: completed" for p in policies], *[f"{p}: r ≤ paper" for p in policies]]
    lines: dict[str, dict[str, RunRow]] = {}
    for row in rows:
        lines.setdefault(row.params.get("row.label", row.label), {})[row.params.get("policy.name", "servo")] = row
    body = []
    for by_policy in lines.values():
        first = next(iter(by_policy.values())).params
        cells = [_policy_cell(by_policy[p]) if p in by_policy else "–" for p in policies]
        done = [("yes" if by_policy[p].metrics.get("completed", 0) >= 0.5 else "no") if p in by_policy else "–"
                for p in policies]
        within = [within_paper_r(by_policy[p]) if p in by_policy else "–" for p in policies]
        body.append([first.get("row.experiment", first.get("motion.name", "")), first.get("row.variation", ""),
                     first.get("paper.probabilistic", "–"), first.get("paper.cnn", "–"), *cells, *done, *within])
    return header, body


def _spread(values: list[float], digits: int) -> str:
    """``median (min–max)`` of ``values``, or '–' when there are none."""
    if not values:
        return "–"
    median = _fmt(float(np.median(values)), digits)
    return median if len(values) == 1 else f"{median} ({_fmt(min(values), digits)}–{_fmt(max(values), digits)})"


def table1_over_seeds(seeds: list[list[RunRow]]) -> tuple[list[str], list[list[str]]]:
    """Table 1 over the follow runs of several whole-pipeline runs (one list of rows per seed): per row and
    policy, the runs completed as k/n (where each lost run was lost), ``r ≤ paper`` as k/n, and the completed
    runs' MAE r (|r − r0| where the set-point is not zero) and θ as median (min–max)."""
    policies = list(dict.fromkeys(p for rows in seeds for p in policies_of(rows)))
    header = ["experiment", "variation", "paper: deep CNN",
              *[f"{p}: {column}" for p in policies
                for column in ("completed", "MAE r (mm)", "MAE θ (°)", "r ≤ paper")]]
    lines: dict[str, dict[str, list[RunRow]]] = {}
    for rows in seeds:
        latest = {(r.params.get("row.label", r.label), r.params.get("policy.name", "servo")): r for r in rows}
        for (label, policy), row in latest.items():
            lines.setdefault(label, {}).setdefault(policy, []).append(row)
    body = []
    for by_policy in lines.values():
        first = next(iter(by_policy.values()))[0].params
        cells = [first.get("row.experiment", first.get("motion.name", "")), first.get("row.variation", ""),
                 first.get("paper.cnn", "–")]
        for policy in policies:
            runs = by_policy.get(policy, [])
            done = [r for r in runs if r.metrics.get("completed", 0.0) >= 0.5]
            lost = [f"{_fmt(r.metrics.get('progress_mm'), 0)} of {_fmt(r.metrics.get('contour_length_mm'), 0)} mm"
                    for r in runs if r not in done]
            within = [within_paper_r(r) for r in runs]
            r_key = "mae_r_from_setpoint_mm" if any(
                abs(float(r.metrics.get("setpoint_r_mm", r.params.get("policy.setpoint_r_mm", 0)) or 0)) > 0
                for r in runs) else "mae_r_mm"
            cells += [f"{len(done)}/{len(runs)}" + (f" (lost at {', '.join(lost)})" if lost else ""),
                      _spread([r.metrics[r_key] for r in done if r_key in r.metrics], 2),
                      _spread([r.metrics["mae_theta_deg"] for r in done if "mae_theta_deg" in r.metrics], 1),
                      "–" if all(w == "–" for w in within) else f"{within.count('yes')}/{len(within)}"]
        body.append(cells)
    return header, body


def is_3d_row(row: RunRow) -> bool:
    """Whether a follow run followed a 3-D surface or edge (its ``touchlab.follow`` tag: ``3d-surface``, ``3d-edge``)."""
    return row.tags.get("touchlab.follow", "").startswith("3d")


def table3d(rows: list[RunRow]) -> tuple[list[str], list[list[str]]]:
    """The 3-D table in Table 1's style, one line per run: object, mode, robot, perception, completion, path
    length and the mean absolute true errors (MAE) from the target pose: depth and tilt and, on an edge, offset
    and yaw ('–' on a surface)."""
    header = ["experiment", "mode", "robot", "perception", "completed", "steps", "path (mm)", "route (mm)",
              "MAE depth (mm)", "MAE tilt (°)", "MAE offset (mm)", "MAE yaw (°)"]
    body = []
    for row in rows:
        p, m = row.params, row.metrics
        done = m.get("completed", 0.0) >= 0.5
        reason = row.tags.get("failure_reason", "")
        body.append([
            p.get("row.experiment", p.get("object.name", row.label)), p.get("row.mode", p.get("motion.name", "")),
            p.get("robot.name", ""), p.get("perception.name", ""),
            "yes" if done else f"no ({_fmt(m.get('progress_mm'), 0)} of {_fmt(m.get('route_length_mm'), 0)} mm"
                                 + (f": {reason.split(':')[0]}" if reason else "") + ")",
            _fmt(m.get("steps"), 0), _fmt(m.get("distance_mm"), 0), _fmt(m.get("route_length_mm"), 0),
            _fmt(m.get("mae_depth_mm"), 3), _fmt(m.get("mae_tilt_deg"), 2), _fmt(m.get("mae_offset_mm"), 3),
            _fmt(m.get("mae_yaw_deg"), 2),
        ])
    return header, body
