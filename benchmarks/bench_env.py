"""Steps per second of the Gymnasium environment ``touchlab/EdgeFollow-v0``, tapping and sliding.

Each repeat resets the env (untimed) and times ``env.step`` over ``--steps`` steps of the servo on
the true edge pose (:class:`touchlab.envs.agents.OracleServoAgent`: the sensor stays on the edge,
as a trained agent's would); an episode that ends (the disk completes in 111 steps) is reset
untimed and the count goes on. Prints the median steps/s over the repeats with min and max, and,
measured in the same process for scale, the follow loop's own step with the same oracle servo
(``bench_follow.time_steps``: sense + perceive + plan, the tracker and stop checks outside its timing).

    .venv/bin/python benchmarks/bench_env.py                      # 5 repeats x 200 steps, disk
    .venv/bin/python benchmarks/bench_env.py --repeats 3 --steps 100 --override object=brick
"""
from __future__ import annotations

import argparse
import os
import platform
import time

import gymnasium as gym
import numpy as np
import torch

import touchlab.envs  # noqa: F401 - registers the ids
from bench_follow import time_steps
from touchlab.envs.agents import OracleServoAgent


def steps_per_second(motion: str, overrides: list[str], steps: int, repeats: int) -> list[float]:
    """One steps/s figure per repeat: ``steps`` timed ``env.step`` calls, resets untimed."""
    env = gym.make("touchlab/EdgeFollow-v0", motion=motion, overrides=overrides)
    agent = OracleServoAgent(env)
    rates = []
    for repeat in range(repeats):
        obs, _ = env.reset(seed=repeat)
        elapsed = 0.0
        for _ in range(steps):
            action = agent(obs)
            began = time.perf_counter()
            obs, _, terminated, truncated, _ = env.step(action)
            elapsed += time.perf_counter() - began
            if terminated or truncated:
                obs, _ = env.reset()
        rates.append(steps / elapsed)
    env.close()
    return rates


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=200, help="timed steps per repeat")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--override", action="append", default=[], help="a conf/env.yaml override (repeatable)")
    args = parser.parse_args()
    torch.set_num_threads(1)
    print(f"{platform.machine()}, {os.cpu_count()} cores, gymnasium {gym.__version__}; one env, one process; "
          f"{args.repeats} repeats x {args.steps} steps of the oracle servo; overrides {args.override or 'none'}")
    print(f"{'motion':<7}{'steps/s (median)':>17}{'min':>8}{'max':>8}{'ms/step':>9}{'follow loop ms/step':>21}")
    for motion in ("tap", "slide"):
        rates = steps_per_second(motion, args.override, args.steps, args.repeats)
        median = float(np.median(rates))
        loop = time_steps(motion, None, max(30, args.steps // 2))["total"] if not args.override else float("nan")
        print(f"{motion:<7}{median:>17.0f}{min(rates):>8.0f}{max(rates):>8.0f}{1e3 / median:>9.2f}{loop:>21.2f}")


if __name__ == "__main__":
    main()
