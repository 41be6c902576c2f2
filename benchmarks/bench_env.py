"""Steps per second of the Gymnasium environment ``touchlab/EdgeFollow-v0``, tapping and sliding.

Each repeat resets the env (untimed) and times ``env.step`` over ``--steps`` steps of the servo on
the true edge pose (:class:`touchlab.envs.agents.OracleServoAgent`: the sensor stays on the edge,
as a trained agent's would); an episode that ends (the disk completes in 111 steps) is reset
untimed and the count goes on. Prints the median steps/s over the repeats with min and max, and,
measured in the same process for scale, the follow loop's own step with the same oracle servo
(``bench_follow.time_steps``: sense + perceive + plan, the tracker and stop checks outside its timing).

The vector env (``touchlab.envs.edge_follow_vector.EdgeFollowVectorEnv``, tapping) is timed after,
the same way: ``--vector-envs`` members, each repeat ``--vector-steps`` timed ``step`` calls of random
actions in [-0.3, 0.3]² (members that end are autoreset inside ``step``, which is timed: that is how a
trainer sees it), counting one env step per member per call; beside it the single tapping env with
the same random actions, in the same run, and their ratio. OpenCV is held to one thread for both.

    .venv/bin/python benchmarks/bench_env.py                      # 5 repeats x 200 steps, disk
    .venv/bin/python benchmarks/bench_env.py --repeats 3 --steps 100 --override object=brick
    .venv/bin/python benchmarks/bench_env.py --vector-envs 128 --vector-steps 20
"""
from __future__ import annotations

import argparse
import os
import platform
import time

import cv2
import gymnasium as gym
import numpy as np
import torch

import touchlab.envs  # noqa: F401 - registers the ids
from bench_follow import time_steps
from touchlab.envs.agents import OracleServoAgent
from touchlab.envs.edge_follow_vector import EdgeFollowVectorEnv
from touchlab.envs.vector_workers import EdgeFollowVectorWorkers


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


def random_actions(rng: np.random.Generator, count: int) -> np.ndarray:
    """``count`` random actions in [-0.3, 0.3]²: the sensor wanders near the edge, episodes end and reset."""
    return rng.uniform(-0.3, 0.3, (count, 2)).astype(np.float32)


def single_random_rate(overrides: list[str], steps: int, repeats: int) -> tuple[list[float], list[float]]:
    """Steps/s of one tapping env stepped with random actions (resets untimed), per repeat: by the wall clock
    and per second of this process's CPU time."""
    env = gym.make("touchlab/EdgeFollow-v0", overrides=overrides)
    rng, wall, cpu = np.random.default_rng(0), [], []
    for repeat in range(repeats):
        env.reset(seed=repeat)
        elapsed = elapsed_cpu = 0.0
        for action in random_actions(rng, steps):
            began, began_cpu = time.perf_counter(), time.process_time()
            _, _, terminated, truncated, _ = env.step(action)
            elapsed += time.perf_counter() - began
            elapsed_cpu += time.process_time() - began_cpu
            if terminated or truncated:
                env.reset()
        wall.append(steps / elapsed)
        cpu.append(steps / elapsed_cpu)
    env.close()
    return wall, cpu


def vector_rate(overrides: list[str], members: int, steps: int, repeats: int,
                workers: int = 1) -> tuple[list[float], list[float]]:
    """Env steps/s (members x calls / time) of the vector env stepped with random actions, per repeat, by the
    wall clock and per CPU second of this process (NaN with ``workers`` > 1: the members then run in that
    many processes, ``EdgeFollowVectorWorkers``)."""
    vector = (EdgeFollowVectorEnv(members, overrides) if workers == 1
              else EdgeFollowVectorWorkers(members, workers=workers, overrides=overrides))
    rng, wall, cpu = np.random.default_rng(0), [], []
    vector.reset(seed=0)
    vector.step(random_actions(rng, members))  # warms up (the batch's dot sprites)
    for repeat in range(repeats):
        vector.reset(seed=repeat)
        began, began_cpu = time.perf_counter(), time.process_time()
        for _ in range(steps):
            vector.step(random_actions(rng, members))
        wall.append(members * steps / (time.perf_counter() - began))
        cpu.append(members * steps / (time.process_time() - began_cpu) if workers == 1 else float("nan"))
    vector.close()
    return wall, cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=200, help="timed steps per repeat")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--override", action="append", default=[], help="a conf/env.yaml override (repeatable)")
    parser.add_argument("--vector-envs", type=int, default=64, help="members of the vector env (0 = skip it)")
    parser.add_argument("--vector-steps", type=int, default=20, help="timed vector steps per repeat")
    parser.add_argument("--workers", type=int, default=2, help="processes of the split vector env (1 = skip it)")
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
    if args.vector_envs > 0:
        cv2.setNumThreads(1)
        single = single_random_rate(args.override, args.steps, args.repeats)
        rows = [("single", single),
                (f"vector x{args.vector_envs}", vector_rate(args.override, args.vector_envs, args.vector_steps,
                                                           args.repeats))]
        if args.workers > 1:
            rows.append((f"vector x{args.vector_envs}, {args.workers} procs",
                         vector_rate(args.override, args.vector_envs, args.vector_steps, args.repeats, args.workers)))
        print(f"\ntapping, random actions, OpenCV 1 thread per process; {args.repeats} repeats; steps/s by the wall "
              "clock and per CPU second of this process")
        print(f"{'env':<26}{'wall (median)':>14}{'min':>8}{'max':>8}{'x single':>10}{'cpu (median)':>14}")
        for label, (wall, cpu) in rows:
            print(f"{label:<26}{np.median(wall):>14.0f}{min(wall):>8.0f}{max(wall):>8.0f}"
                  f"{np.median(wall) / np.median(single[0]):>10.1f}{np.median(cpu):>14.0f}")

if __name__ == "__main__":
    main()
