"""Images per second of the simulated TacTip during taps on the disk's 12 o'clock edge.

Usage: .venv/bin/python benchmarks/bench_sensor.py [--taps 50] [--repeats 7] [--flex-taps 10] [--flex-repeats 3]
                                                   [--sensor gelsight_sim ...] [--batch 128] [--batch-repeats 3]
Each repeat runs ``--taps`` full taps (robot moves + one sensor read per frame, ~21 frames each) at
random (r, θ) on the edge; the rate counts every frame of the tap, so it includes the robot and
MuJoCo kinematics, not just the sensor model. The soft-pad reference ``tactip_flex`` is timed the
same way with fewer taps and reported in taps/s as well (``--flex-taps 0`` skips it). Each
``--sensor OPTION`` (e.g. a plugin's ``gelsight_sim``) is timed like the raster path, after it.

The batched renderer (``touchlab.sensor.tactip_batch.TactipBatch``) is timed last, beside the single
sensor on the same frames: ``--batch`` taps' poses are recorded once, then each repeat reads them
through one ``TactipSim`` (a reset per tap, ``read`` alone timed) and through a batch of ``--batch``
members (one ``read`` per frame of all the taps together); the ratio is of the two medians of that run.
OpenCV is held to one thread there (``cv2.setNumThreads(1)``), so both figures are one core's.
"""
from __future__ import annotations

import argparse
import math
import platform
import time

import cv2
import numpy as np

import touchlab  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from touchlab.config import compose
from touchlab.motion import Tap
from touchlab.pose import Pose
from touchlab.rig import build_rig
from touchlab.sensor.tactip_batch import TactipBatch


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


def tap_poses(rig, taps: int, seed: int = 0) -> np.ndarray:
    """The sensor poses ``[taps, frames, 6]`` of ``taps`` whole taps at random (r, θ) on the disk's 12 o'clock edge."""
    tap, rng = Tap(), np.random.default_rng(seed)
    radius = rig.object.contour.points[:, 1].max()
    poses = []
    for _ in range(taps):
        r, theta = rng.uniform(-6e-3, 9e-3), math.radians(rng.uniform(-45, 45))
        rig.sensor.reset()
        result = tap.run(rig.robot, rig.sensor, Pose(0.0, radius + r, 0.0, yaw=math.pi / 2 + theta))
        poses.append([p.as_array() for p in result.poses])
    return np.array(poses)


def bench_batched(taps: int, repeats: int) -> dict[str, list[float]]:
    """Images/s of one ``TactipSim`` and of a ``TactipBatch`` of ``taps`` members on the same tap frames, per
    repeat: by the wall clock and per second of this process's CPU time (a loaded machine's fairer figure)."""
    rates: dict[str, list[float]] = {"single": [], "batch": [], "single cpu": [], "batch cpu": []}
    with build_rig(compose("show", ["sensor.height_source=raster"])) as rig:
        poses = tap_poses(rig, taps)
        sensor, world = rig.sensor, rig.world
        batch = TactipBatch(sensor, taps)
        images = poses[:, :, 0].size
        for repeat in range(repeats + 1):  # the first repeat warms caches (and draws the batch's dot sprites)
            wall = cpu = 0.0
            for tap in poses:
                sensor.reset(seed=repeat)
                for pose in tap:
                    world.set_sensor_pose(Pose.from_array(pose))
                    began, began_cpu = time.perf_counter(), time.process_time()
                    sensor.read()
                    wall += time.perf_counter() - began
                    cpu += time.process_time() - began_cpu
            began, began_cpu = time.perf_counter(), time.process_time()
            batch.reset([repeat] * taps)
            for frame in range(poses.shape[1]):
                batch.read(poses[:, frame])
            batch_wall, batch_cpu = time.perf_counter() - began, time.process_time() - began_cpu
            if repeat:
                for key, seconds in (("single", wall), ("single cpu", cpu), ("batch", batch_wall), ("batch cpu", batch_cpu)):
                    rates[key].append(images / seconds)
    return rates


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--taps", type=int, default=50, help="taps per repeat (0 = only the batched comparison)")
    parser.add_argument("--repeats", type=int, default=7, help="timed repeats per path (median reported)")
    parser.add_argument("--flex-taps", type=int, default=10, help="tactip_flex taps per repeat (0 = skip)")
    parser.add_argument("--flex-repeats", type=int, default=3, help="tactip_flex timed repeats")
    parser.add_argument("--sensor", action="append", default=[], help="another sensor option to time (repeatable)")
    parser.add_argument("--batch", type=int, default=128, help="taps (batch members) of the batched comparison (0 = skip)")
    parser.add_argument("--batch-repeats", type=int, default=3, help="timed repeats of the batched comparison")
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {platform.processor() or platform.platform()}, python {platform.python_version()}")
    cases = [("raster", ["sensor.height_source=raster"], args.taps, args.repeats),
             ("depth_camera", ["sensor.height_source=depth_camera"], args.taps, args.repeats)] if args.taps > 0 else []
    if args.flex_taps > 0:
        cases.append(("tactip_flex", ["sensor=tactip_flex"], args.flex_taps, args.flex_repeats))
    cases += [(name, [f"sensor={name}"], args.taps, args.repeats) for name in args.sensor if args.taps > 0]
    if cases:
        print(f"{'path':<14}{'images/s (median)':>19}{'min':>9}{'max':>9}{'taps/s':>9}   repeats x taps")
    for label, overrides, taps, repeats in cases:
        rates = bench(overrides, taps, repeats)
        median = np.median(rates)
        print(f"{label:<14}{median:>19.0f}{min(rates):>9.0f}{max(rates):>9.0f}{median / 21:>9.2f}   {len(rates)} x {taps}")
    if args.batch > 0:
        cv2.setNumThreads(1)
        rates = bench_batched(args.batch, args.batch_repeats)
        print(f"\nsensor read alone, one core (OpenCV 1 thread), the same {args.batch} taps x 21 frames, "
              f"{args.batch_repeats} repeats; images/s by the wall clock and per CPU second:")
        print(f"{'path':<14}{'wall (median)':>15}{'min':>8}{'max':>8}{'cpu (median)':>15}")
        for label, key in (("single", "single"), (f"batch {args.batch}", "batch")):
            wall, cpu = rates[key], rates[f"{key} cpu"]
            print(f"{label:<14}{np.median(wall):>15.0f}{min(wall):>8.0f}{max(wall):>8.0f}{np.median(cpu):>15.0f}")
        print(f"batched / single: {np.median(rates['batch']) / np.median(rates['single']):.1f}x (wall), "
              f"{np.median(rates['batch cpu']) / np.median(rates['single cpu']):.1f}x (cpu)")

if __name__ == "__main__":
    main()
