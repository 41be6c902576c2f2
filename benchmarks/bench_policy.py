"""Time per follow step of policy=filtered against policy=servo (target: filtered ≤ 2× servo).

Two figures per motion: the whole step inside the real loop (``bench_follow.time_steps``: sense +
predict + plan on the disk, median after warm-up), and the policy's ``decide`` alone (µs) on a
recorded stream of noisy readings. The two policies are timed alternately, so a machine busy with
other work slows both alike.

    .venv/bin/python benchmarks/bench_policy.py --model A/model.pt
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from bench_follow import time_steps  # noqa: E402

from touchlab.config import compose  # noqa: E402
from touchlab.plugins import build_kind  # noqa: E402
from touchlab.perception.base import EdgeEstimate  # noqa: E402
from touchlab.policy.base import Observation  # noqa: E402
from touchlab.pose import Pose  # noqa: E402

POLICIES = ("servo", "filtered")


def decide_us(policy_name: str, n: int = 2000) -> float:
    """Median µs of one ``decide`` on noisy readings of a straight edge."""
    policy = build_kind("policy", compose("follow", [f"policy={policy_name}"]).policy)
    rng = np.random.default_rng(0)
    readings = [Observation(EdgeEstimate(float(r), float(t), 1e-4, 0.01), Pose()) for r, t in
                zip(rng.normal(0, 5e-4, n), rng.normal(0, math.radians(5), n), strict=True)]
    times = []
    for obs in readings:
        began = time.perf_counter()
        policy.decide(obs)
        times.append(time.perf_counter() - began)
    return float(np.median(times) * 1e6)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", help="model.pt (none: the oracle)")
    parser.add_argument("--steps", type=int, default=40, help="timed steps per case and round")
    parser.add_argument("--rounds", type=int, default=2, help="alternating rounds of servo and filtered")
    args = parser.parse_args()
    model = args.model
    print(f"{'motion':<7}{'policy':<10}{'decide µs':>10}{'step ms':>9}{'think ms':>10}")
    for motion in ("tap", "slide"):
        step: dict[str, list[float]] = {p: [] for p in POLICIES}
        think: dict[str, list[float]] = {p: [] for p in POLICIES}
        for _ in range(args.rounds):
            for policy in POLICIES:
                t = time_steps(motion, model, args.steps, policy=policy)
                step[policy].append(t["total"])
                think[policy].append(t["think"])
        for policy in POLICIES:
            print(f"{motion:<7}{policy:<10}{decide_us(policy):>10.1f}{np.median(step[policy]):>9.2f}"
                  f"{np.median(think[policy]):>10.2f}")
        ratio = np.median(step["filtered"]) / np.median(step["servo"])
        print(f"{motion}: filtered / servo step time = {ratio:.2f} ({'within' if ratio <= 2 else 'over'} the 2× budget)")


if __name__ == "__main__":
    main()
