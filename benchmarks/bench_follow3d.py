"""Steps per second of a 3-D follow step (the pose servo on a 3-D object) beside a planar one (the paper's servo).

Both with oracle perception (no model: the loop, the robot's motion and the simulated sensor's frames are
timed, not a network), built from ``conf/follow.yaml`` as ``touchlab follow`` builds them:

* planar: tapping round the 105 mm disk (``motion=tap``, ``policy=servo``, ``perception=oracle``);
* 3-D: ``+experiment=surface_dome`` (``motion=tap3d``, ``policy=pose_servo``, ``perception=pose_oracle``)
  and, with ``--edge``, ``+experiment=edge3d_ring``.

A step is the loop's whole iteration (contact + perception + policy + the ground truth's bookkeeping);
the figure is the median over the timed steps after a few warm-up steps, as steps/s and ms per step.

    .venv/bin/python benchmarks/bench_follow3d.py                  # sim robot, 30 timed steps each
    .venv/bin/python benchmarks/bench_follow3d.py --robot arm --steps 10 --edge
"""
from __future__ import annotations

import argparse
import time
from collections.abc import Sequence

import numpy as np

from touchlab.config import compose
from touchlab.follow import FollowSettings, follow
from touchlab.follow3d import Follow3DSettings, follow3d
from touchlab.follow_plugins import build_motion, build_perception, build_pose_perception
from touchlab.plugins import build_kind
from touchlab.rig import build_rig

WARMUP = 3


def step_times(overrides: Sequence[str], steps: int, three_d: bool) -> np.ndarray:
    """Seconds of each timed loop iteration (the ones after ``WARMUP``) of a follow built from ``overrides``."""
    cfg = compose("follow", list(overrides))
    stamps: list[float] = []
    with build_rig(cfg) as rig:
        policy = build_kind("policy", cfg.policy)
        stamps.append(time.perf_counter())

        def on_step(record: object) -> None:
            stamps.append(time.perf_counter())

        if three_d:
            follow3d(rig.robot, rig.sensor, rig.object, build_motion(cfg), build_pose_perception(cfg, rig.object),
                     policy, Follow3DSettings(max_steps=steps + WARMUP), on_step)
        else:
            follow(rig.robot, rig.sensor, rig.object.contour, build_motion(cfg),
                   build_perception(cfg, rig.object.contour), policy, FollowSettings(max_steps=steps + WARMUP),
                   on_step)
    times = np.diff(stamps)[WARMUP:]
    if len(times) < 1:
        raise SystemExit(f"{' '.join(overrides)}: the follow stopped after {len(stamps) - 1} steps")
    return times


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=30, help="timed steps per follow (after 3 warm-up steps)")
    parser.add_argument("--robot", default="sim", help="robot option (sim | arm)")
    parser.add_argument("--edge", action="store_true", help="also time a 3-D edge follow (the ring's rim)")
    args = parser.parse_args(argv)
    robot = f"robot={args.robot}"
    cases = [("planar: disk, tap, servo", ["motion=tap", "policy=servo", "perception=oracle", robot], False),
             ("3-D surface: dome, tap3d, pose_servo", ["+experiment=surface_dome", robot], True)]
    if args.edge:
        cases.append(("3-D edge: ring, tap3d, pose_servo", ["+experiment=edge3d_ring", robot], True))
    print(f"{'follow step':<40} {'steps/s':>8} {'ms (median)':>12} {'ms (p90)':>9} {'steps':>6}")
    for name, overrides, three_d in cases:
        times = step_times(overrides, args.steps, three_d)
        median = float(np.median(times))
        print(f"{name:<40} {1.0 / median:8.1f} {median * 1e3:12.1f} {np.percentile(times, 90) * 1e3:9.1f} "
              f"{len(times):6d}")


if __name__ == "__main__":
    main()
