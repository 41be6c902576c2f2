"""Follow a list of experiments (or object/motion pairs) with several policies and print one Markdown table.

    python scripts/compare_policies.py --model A.pt --policy servo --policy filtered \
        --policy "filtered policy.filter=false" --run +experiment=table1_tap_depth_m1p5 \
        --run "object=ellipse motion=slide"

Each cell is an ordinary ``touchlab follow`` (tracking off, its files under ``--out``) composed from
the run's and the policy's overrides; ``--model`` twice or more is an ensemble. Errors are against the true contour,
``|r − r0|`` against the policy's set-point.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import re
from pathlib import Path

from omegaconf import open_dict

from touchlab.config import compose
from touchlab.jobs import follow
from touchlab.tracking import step_dir


def follow_metrics(overrides: list[str], out: Path) -> dict[str, float]:
    """One untracked follow writing its steps.csv and trajectory plot into ``out``; its metrics."""
    cfg = compose("follow", ["tracking.enabled=false", *overrides])
    with open_dict(cfg):
        cfg.pop("hydra", None)
    with contextlib.redirect_stdout(io.StringIO()), step_dir(out):
        return follow.run(cfg)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", action="append", default=[], help="model.pt (twice or more: an ensemble)")
    parser.add_argument("--policy", action="append", required=True,
                        help="policy overrides, e.g. 'filtered policy.retap=false'")
    parser.add_argument("--run", action="append", required=True, help="follow overrides naming one run")
    parser.add_argument("--oracle", action="store_true", help="perception=oracle instead of the model")
    parser.add_argument("--out", default="outputs/compare_policies",
                        help="each follow's steps.csv and trajectory plot go to a folder under this")
    args = parser.parse_args()
    if args.oracle:
        perception = ["perception=oracle"]
    elif len(args.model) == 1:
        perception = [f"model_path={args.model[0]}"]
    else:
        perception = [f"model_path=[{','.join(args.model)}]"]
    print("| run | policy | completed | steps | progress (mm) | MAE r (mm) | MAE \\|r − r0\\| (mm) | MAE θ (°) |")
    print("|---|---|---|---|---|---|---|---|")
    for run in args.run:
        for policy in args.policy:
            name, *extra = policy.split()
            out = Path(args.out) / re.sub(r"[^A-Za-z0-9._=-]+", "_", f"{run} {policy}").strip("_")
            m = follow_metrics([*run.split(), *perception, f"policy={name}", *extra], out)
            print(f"| {run} | {policy} | {'yes' if m['completed'] else 'no'} | {m['steps']:.0f} | "
                  f"{m['progress_mm']:.0f}/{m['contour_length_mm']:.0f} | {m['mae_r_mm']:.2f} | "
                  f"{m['mae_r_from_setpoint_mm']:.2f} | {m['mae_theta_deg']:.1f} |", flush=True)


if __name__ == "__main__":
    main()
