"""Collection's batched renderer: B taps recorded together through one :class:`TactipBatch`.

On ``robot=sim`` a tap is kinematic (the sensor body is set to each pose), so the frames' poses of
:meth:`Tap.run` follow from the tap's contact pose, depth and shear alone: :func:`tap_frame_poses`
works them out with ``Tap.run``'s arithmetic, and :class:`BatchedTaps` reads B taps' frames in one
``TactipBatch.read`` per frame, each member reset with its tap's seed as collect resets the single
sensor. Member i's pixels equal a lone member's exactly (each member's arithmetic is its own), so a
collection gives the same bytes for any batch size or worker count; against the single-image path
they agree within the batched renderer's tolerance (tests/test_tactip_batch.py), which is why the
batched path is a setting of its own (``collect.batch``), not a replacement of the default.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from omegaconf import DictConfig

from touchlab.motion import Motion, peak_frames, peak_window
from touchlab.motion.frames import rms_change
from touchlab.motion.tap import Tap
from touchlab.pose import Pose
from touchlab.rig import Rig
from touchlab.robot.sim import SimRobot
from touchlab.sensor.tactip_batch import TactipBatch
from touchlab.sensor.tactip_sim import TactipSim

PARKED_HEIGHT = 0.05  # m above the top: where an unused member of a short last batch is read (no contact)


def batch_refusal(cfg: DictConfig, rig: Rig, motion: Motion, sensor_keys: Sequence[str]) -> str | None:
    """Why ``collect.batch`` cannot render this configuration (None when it can): the fix named in each reason."""
    if not isinstance(motion, Tap):
        return f"motion={motion.name} is not a tap (the batched renderer works out Tap.run's poses); use motion=tap"
    if not isinstance(rig.robot, SimRobot):
        return f"robot={rig.robot.name} is not robot=sim (the taps' poses are worked out, not measured)"
    if not isinstance(rig.sensor, TactipSim):
        return f"sensor={rig.sensor.name} is not a tactip_sim sensor (the batched renderer is TactipSim's)"
    if sensor_keys:
        return (f"sensor_randomization varies sensor keys ({', '.join(sensor_keys)}), each tap its own sensor; "
                "the batch shares one (only preprocess.threshold_offset may be randomised)")
    try:
        TactipBatch(rig.sensor, 1)
    except Exception as exc:  # noqa: BLE001 - TactipBatch's refusal is the reason, with its fix
        return str(exc)
    return None


def tap_frame_poses(robot: SimRobot, tap: Tap, contact: Pose, depth: float | None = None,
                    shear: Pose | None = None) -> tuple[np.ndarray, int]:
    """The poses ``[frames, 6]`` (``Pose.as_array`` columns) at which ``Tap.run`` reads the sensor for a tap at
    ``contact``, and its ``read_index``, from ``Tap.legs`` (as ``Tap.run``) with ``Pose.interpolate``'s arithmetic."""
    _, current, legs = tap.legs(robot, contact, depth, shear)
    robot.check(current)
    poses, read_index = [current], 0
    for leg, (target, duration) in enumerate(legs):
        robot.check(target)
        if leg == len(legs) - 1:
            read_index = len(poses) - 1
        steps = max(1, int(round(duration * robot.frame_rate)))
        poses += [current.interpolate(target, k / steps) for k in range(1, steps + 1)]
        current = poses[-1]
    return np.array([pose.as_array() for pose in poses]), read_index


class BatchedTaps:
    """Records up to ``size`` taps at once on ``rig`` (robot=sim, tactip_sim) with ``tap``: each tap's kept
    frames (``keep``: around the peak, or at the read pose) and the depth (m below the top) of their centre."""

    def __init__(self, rig: Rig, tap: Tap, size: int, keep: str, frames_kept: int) -> None:
        self.rig, self.tap = rig, tap
        self.batch = TactipBatch(rig.sensor, size)
        self.keep, self.frames_kept = keep, frames_kept

    @property
    def size(self) -> int:
        """Taps recorded per call at most."""
        return self.batch.count

    def record(self, taps: Sequence[tuple[Pose, Pose | None, float]], seeds: Sequence[int],
               processes: Sequence[Callable[[np.ndarray], np.ndarray] | None]) -> list[tuple[np.ndarray, float]]:
        """Taps ``(contact, shear, depth)`` with their sensor seeds and preprocessing (None: none), in order.

        The frames stop once every tap's kept window is in: with ``keep=peak`` as ``Tap.run``'s ``stop_after_peak``
        (rising, and the window's frames after the largest change so far read), with ``keep=read`` once the
        frames around the read pose are read; the lift after it is not rendered."""
        robot = self.rig.robot
        paths = [tap_frame_poses(robot, self.tap, contact, depth, shear) for contact, shear, depth in taps]
        frames = max(len(poses) for poses, _ in paths)
        parked = np.zeros(6)
        parked[2] = robot.surface_z + PARKED_HEIGHT
        poses = np.empty((self.size, frames, 6))
        poses[:] = parked
        for i, (path, _) in enumerate(paths):
            poses[i, :len(path)] = path
            poses[i, len(path):] = path[-1]  # a shorter tap waits at its last pose (its frames are not kept)
        self.batch.reset(list(seeds) + [0] * (self.size - len(taps)))
        images = np.empty((self.size, frames, *self.batch.image_shape), dtype=np.uint8)
        ends = self._stops(images, poses, paths)
        out = []
        for i, ((path, read_index), process) in enumerate(zip(paths, processes)):
            tap_images = images[i, :ends[i]]
            if self.keep == "peak":
                kept, centre = peak_frames(tap_images, self.frames_kept, return_peak=True)
            else:
                centre = read_index
                kept = tap_images[peak_window(centre, self.frames_kept, len(tap_images))]
            if process is not None:
                kept = np.stack([process(frame) for frame in kept])
            out.append((kept, robot.surface_z - float(path[centre, 2])))
        return out

    def _stops(self, images: np.ndarray, poses: np.ndarray, paths: list[tuple[np.ndarray, int]]) -> list[int]:
        """Read the frames into ``images`` until every tap's kept window is in; each tap's frame count read."""
        keep, after = self.frames_kept, self.frames_kept - 1 - self.frames_kept // 2
        ends = [len(path) if self.keep == "peak" else min(len(path), max(read + keep - keep // 2, keep))
                for path, read in paths]
        best, peak = [0.0] * len(paths), [0] * len(paths)
        for k in range(poses.shape[1]):
            images[:, k] = self.batch.read(poses[:, k])
            if self.keep == "peak":
                for i, (path, read) in enumerate(paths):
                    if k >= ends[i] or k == 0:
                        continue
                    change = rms_change(images[i, k], images[i, 0])
                    if change > best[i]:
                        best[i], peak[i] = change, k
                    if k > read and k - peak[i] >= after:
                        ends[i] = k + 1
            if all(k + 1 >= end for end in ends):
                break
        return ends
