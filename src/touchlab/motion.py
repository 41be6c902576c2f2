"""Motion primitives built from ``conf/motion/*.yaml``: a vertical tap and a constant-depth slide.

Depths and heights are measured from the object's top surface (``robot.surface_z``); the contact
poses given here supply x, y, roll, pitch and yaw, and their z is replaced.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from touchlab.errors import TouchlabError
from touchlab.pose import Pose
from touchlab.robot.base import RobotBackend
from touchlab.sensor.base import SensorBackend
from touchlab.validate import check_number

MM = 1e-3


def _positive(kind: str, key: str, value: float, allow_zero: bool = False) -> float:
    """``value`` as a float, positive (or ≥ 0), else an error naming the key."""
    return check_number(f"{kind} key {key}", value, 0, open_lo=not allow_zero)


@dataclass(frozen=True)
class TapResult:
    """The frames of one tap (``[n, H, W]`` uint8), the pose each was taken at (``robot.frame_pose``),
    and ``read_index``: the frame at the bottom of the press (after the shear slide, when there is one),
    the one whose pose the tap was aimed at."""

    frames: np.ndarray
    poses: list[Pose]
    read_index: int = 0


class Tap:
    """From ``start_above_mm`` above the surface straight down ``depth_mm`` and back up over ``duration_s``.

    A tap with a shear perturbation presses at the contact pose minus the shear, slides by the
    shear to the contact pose over ``shear_duration_s`` (taking frames), and then lifts.
    """

    def __init__(self, start_above_mm: float = 1.5, depth_mm: float = 5.0, duration_s: float = 0.7,
                 shear_duration_s: float = 0.3, name: str = "tap") -> None:
        self.name = name
        self.start_above = _positive("motion", "start_above_mm", start_above_mm, allow_zero=True) * MM
        self.depth = _positive("motion", "depth_mm", depth_mm) * MM
        self.duration = _positive("motion", "duration_s", duration_s)
        self.shear_duration = _positive("motion", "shear_duration_s", shear_duration_s)

    def run(self, robot: RobotBackend, sensor: SensorBackend, contact: Pose,
            stop_after_peak: int | None = None, depth: float | None = None,
            shear: Pose | None = None) -> TapResult:
        """Tap at ``contact`` (its z is ignored), one frame at the start and one per robot frame after.

        ``depth`` (m) is the pad tip's depth below the surface at the bottom of the press; by default
        the motion's own, ``depth_mm - start_above_mm``. ``shear`` is a work-frame offset (x, y, z,
        roll, pitch, yaw) that the sensor slides through in contact: it presses at the bottom pose
        minus ``shear`` and slides to the bottom pose before lifting.

        With ``stop_after_peak = k`` the frames stop once the sensor is rising and ``k`` frames
        have followed the largest RMS change so far (the peak of :func:`peak_frames`); the robot
        then goes straight back up. On the way up the contact only lessens, so a window of up to
        2k + 1 frames around the peak is the same as a full tap's; the frames of the lift are saved.
        The sensor is not reset here: the caller decides when contact history and noise restart.
        """
        top = contact.moved(z=robot.surface_z + self.start_above)
        travel = self.depth if depth is None else self.start_above + depth
        bottom = top.moved(z=top.z - travel)
        legs = [(bottom, self.duration / 2)]
        if shear is not None:
            press = Pose.from_array(bottom.as_array() - shear.as_array())
            robot.check(press)
            legs = [(press, self.duration / 2), (bottom, self.shear_duration)]
        start = legs[0][0].moved(z=top.z)
        legs.append((top, self.duration / 2))
        robot.check(bottom)
        robot.move_to(start)
        frames, poses = [sensor.read()], [robot.frame_pose(sensor)]
        changes, peak, read_index = [0.0], 0, 0
        for leg, (target, duration) in enumerate(legs):
            rising = leg == len(legs) - 1
            if rising:
                read_index = len(frames) - 1
            for pose in robot.move_linear(target, duration):
                frames.append(sensor.read())
                poses.append(robot.frame_pose(sensor))
                if stop_after_peak is None:
                    continue
                changes.append(rms_change(frames[-1], frames[0]))
                if changes[-1] > changes[peak]:
                    peak = len(changes) - 1
                if rising and len(frames) - 1 - peak >= stop_after_peak:
                    robot.move_to(top)
                    return TapResult(np.stack(frames), poses, read_index)
        return TapResult(np.stack(frames), poses, read_index)


class Slide:
    """Lower ``drop_mm`` from ``start_above_mm`` into contact once, then move at constant depth."""

    def __init__(self, start_above_mm: float = 1.5, drop_mm: float = 3.0, frames_per_move: int = 5,
                 name: str = "slide") -> None:
        self.name = name
        self.start_above = _positive("motion", "start_above_mm", start_above_mm, allow_zero=True) * MM
        self.drop = _positive("motion", "drop_mm", drop_mm) * MM
        self.frames_per_move = int(_positive("motion", "frames_per_move", frames_per_move))

    def start(self, robot: RobotBackend, sensor: SensorBackend, pose: Pose) -> np.ndarray:
        """Go above ``pose`` (its z is ignored) and lower into contact; returns the frame at the bottom."""
        top = pose.moved(z=robot.surface_z + self.start_above)
        bottom = top.moved(z=top.z - self.drop)
        robot.check(bottom)
        robot.move_to(top)
        for _ in robot.move_linear(bottom, self.frames_per_move / robot.frame_rate):
            frame = sensor.read()
        return frame

    def move(self, robot: RobotBackend, sensor: SensorBackend, target: Pose) -> np.ndarray:
        """Slide to ``target`` at the current depth (its z is ignored): ``frames_per_move`` frames."""
        goal = target.moved(z=robot.commanded_pose.z)
        frames = [sensor.read() for _ in robot.move_linear(goal, self.frames_per_move / robot.frame_rate)]
        return np.stack(frames)

    def lift(self, robot: RobotBackend, sensor: SensorBackend) -> None:
        """Rise back to ``start_above_mm`` above the surface (out of contact)."""
        robot.move_to(robot.commanded_pose.moved(z=robot.surface_z + self.start_above))
        sensor.read()


def peak_frames(frames: np.ndarray, keep: int = 7, return_peak: bool = False):
    """The ``keep`` consecutive frames centred on the largest RMS pixel change from frame 0 (paper §III-C).

    The window is shifted to stay inside the sequence; ``return_peak`` also gives the peak's index.
    """
    frames = np.asarray(frames)
    if not 1 <= keep <= len(frames):
        raise TouchlabError(f"cannot keep {keep} frames of a {len(frames)}-frame sequence")
    peak = int(np.argmax([rms_change(frame, frames[0]) for frame in frames]))
    kept = frames[peak_window(peak, keep, len(frames))]
    return (kept, peak) if return_peak else kept


def peak_window(peak: int, keep: int, length: int) -> slice:
    """The ``keep`` indices centred on ``peak``, shifted to stay inside a ``length``-frame sequence."""
    start = int(np.clip(peak - keep // 2, 0, length - keep))
    return slice(start, start + keep)


def rms_change(frame: np.ndarray, first: np.ndarray) -> float:
    """RMS pixel change of ``frame`` from ``first``: how displaced a tap's frame is (paper §III-C)."""
    return cv2.norm(frame, first, cv2.NORM_L2) / math.sqrt(frame.size)
