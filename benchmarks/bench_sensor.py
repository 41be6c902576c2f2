"""Images per second of the simulated TacTip during taps on the disk's 12 o'clock edge.

Usage: .venv/bin/python benchmarks/bench_sensor.py [--taps 50] [--repeats 7] [--flex-taps 10] [--flex-repeats 3]
                                                   [--sensor gelsight_sim ...]
Each repeat runs ``--taps`` full taps (robot moves + one sensor read per frame, ~21 frames each) at
random (r, θ) on the edge; the rate counts every frame of the tap, so it includes the robot and
MuJoCo kinematics, not just the sensor model. The soft-pad reference ``tactip_flex`` is timed the
same way with fewer taps and reported in taps/s as well (``--flex-taps 0`` skips it). Each
``--sensor OPTION`` (e.g. a plugin's ``gelsight_sim``) is timed like the raster path, after it.
"""
from __future__ import annotations

import argparse
import math
import platform
import time

import numpy as np

import touchlab  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from touchlab.config import compose
from touchlab.motion import Tap
from touchlab.pose import Pose
from touchlab.rig import build_rig


def bench(overrides: list[str], taps: int, repeats: int) -> list[float]:
    """Images/s of each repeat for one sensor configuration."""
    cfg = compose("show", overrides)
    tap = Tap()
    rates = []
    with build_rig(cfg) as rig:
        radius = rig.object.contour.points[:, 1].max()  # the disk's 12 o'clock edge
        rng = np.random.default_rng(0)
        for repeat in range(repeats + 1):  # the first repeat warms caches and the renderer up
            frames = 0
            began = time.perf_counter()
            for _ in range(taps):
                r, theta = rng.uniform(-6e-3, 9e-3), math.radians(rng.uniform(-45, 45))
                rig.sensor.reset()
                result = tap.run(rig.robot, rig.sensor, Pose(0.0, radius + r, 0.0, yaw=math.pi / 2 + theta))
                frames += len(result.frames)
            if repeat:
                rates.append(frames / (time.perf_counter() - began))
    return rates


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--taps", type=int, default=50, help="taps per repeat")
    parser.add_argument("--repeats", type=int, default=7, help="timed repeats per path (median reported)")
    parser.add_argument("--flex-taps", type=int, default=10, help="tactip_flex taps per repeat (0 = skip)")
    parser.add_argument("--flex-repeats", type=int, default=3, help="tactip_flex timed repeats")
    parser.add_argument("--sensor", action="append", default=[], help="another sensor option to time (repeatable)")
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {platform.processor() or platform.platform()}, python {platform.python_version()}")
    print(f"{'path':<14}{'images/s (median)':>19}{'min':>9}{'max':>9}{'taps/s':>9}   repeats x taps")
    cases = [("raster", ["sensor.height_source=raster"], args.taps, args.repeats),
             ("depth_camera", ["sensor.height_source=depth_camera"], args.taps, args.repeats)]
    if args.flex_taps > 0:
        cases.append(("tactip_flex", ["sensor=tactip_flex"], args.flex_taps, args.flex_repeats))
    cases += [(name, [f"sensor={name}"], args.taps, args.repeats) for name in args.sensor]
    for label, overrides, taps, repeats in cases:
        rates = bench(overrides, taps, repeats)
        median = np.median(rates)
        print(f"{label:<14}{median:>19.0f}{min(rates):>9.0f}{max(rates):>9.0f}{median / 21:>9.2f}   {len(rates)} x {taps}")


if __name__ == "__main__":
    main()
