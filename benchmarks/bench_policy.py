"""Time per follow step of the new stack against policy=servo (target: the stack ≤ 2× servo).

Two figures per motion: the whole step inside the real loop (``bench_follow.time_steps``: sense +
predict + plan on the disk, median after warm-up), and the policy's ``decide`` alone (µs) on a
recorded stream of noisy readings. ``servo`` runs on ``--model`` (the paper's training); the stack
is ``policy=filtered`` with ``--stack`` overrides on ``--stack-model`` (twice: an ensemble; none:
``--model``), as ``touchlab reproduce preset=beyond`` follows. The two are timed alternately, so a
machine busy with other work slows both alike.

    .venv/bin/python benchmarks/bench_policy.py --model A/model.pt
    .venv/bin/python benchmarks/bench_policy.py --model A/model.pt --stack-model R0/model.pt \
        --stack-model R1/model.pt --stack "policy.hold_depth=true motion.contact_frames=1"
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

MM = 1e-3


def decide_us(overrides: list[str], n: int = 2000) -> float:
    """Median µs of one ``decide`` on noisy readings of a straight edge at a 1.5 mm contact depth."""
    policy = build_kind("policy", compose("follow", overrides).policy)
    rng = np.random.default_rng(0)
    readings = [Observation(EdgeEstimate(float(r), float(t), 1e-4, 0.01, z=float(z)), Pose(), None, 0, (),
                            1.5 * MM, 1.5 * MM)
                for r, t, z in zip(rng.normal(0, 5e-4, n), rng.normal(0, math.radians(5), n),
                                   rng.normal(1.5 * MM, 2e-4, n), strict=True)]
    times = []
    for obs in readings:
        began = time.perf_counter()
        policy.decide(obs)
        times.append(time.perf_counter() - began)
    return float(np.median(times) * 1e6)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", help="model.pt of servo (none: the oracle)")
    parser.add_argument("--stack-model", action="append", default=[],
                        help="model.pt of the stack (twice or more: an ensemble; none: --model)")
    parser.add_argument("--stack", default="", help="more follow overrides of the stack, e.g. 'policy.hold_depth=true'")
    parser.add_argument("--steps", type=int, default=40, help="timed steps per case and round")
    parser.add_argument("--rounds", type=int, default=2, help="alternating rounds of servo and the stack")
    args = parser.parse_args()
    stack_model = (args.stack_model if len(args.stack_model) > 1 else args.stack_model[0]) if args.stack_model \
        else args.model
    cases = {"servo": (args.model, "servo", []), "stack": (stack_model, "filtered", args.stack.split())}
    print(f"stack: policy=filtered {args.stack} on {stack_model}")
    print(f"{'motion':<7}{'policy':<10}{'decide µs':>10}{'step ms':>9}{'think ms':>10}")
    for motion in ("tap", "slide"):
        step: dict[str, list[float]] = {name: [] for name in cases}
        think: dict[str, list[float]] = {name: [] for name in cases}
        for _ in range(args.rounds):
            for name, (model, policy, overrides) in cases.items():
                t = time_steps(motion, model, args.steps, policy=policy, overrides=overrides)
                step[name].append(t["total"])
                think[name].append(t["think"])
        for name, (_, policy, overrides) in cases.items():
            policy_only = [o for o in overrides if o.startswith("policy.")]
            print(f"{motion:<7}{name:<10}{decide_us([f'policy={policy}', *policy_only]):>10.1f}"
                  f"{np.median(step[name]):>9.2f}{np.median(think[name]):>10.2f}")
        ratio = np.median(step["stack"]) / np.median(step["servo"])
        print(f"{motion}: stack / servo step time = {ratio:.2f} ({'within' if ratio <= 2 else 'over'} the 2× budget)")


if __name__ == "__main__":
    main()
