"""Motions to a whole target pose along the sensor axis, for a pose servo on a 3-D surface or edge.

The planar tap and slide press straight down from a height over the object's top; on a curved top the
pose servo sets every coordinate of the contact itself (its depth below the surface along the normal
included), so these motions go to the target pose exactly, approaching and leaving along the sensor
axis: :class:`AxialTap` from ``retract_mm`` back along the axis, in and out again; :class:`AxialSlide`
lowers along the axis once and then moves from contact pose to contact pose in contact.
"""
from __future__ import annotations

import numpy as np

from touchlab.errors import SafetyLimitError
from touchlab.motion.base import Contact, Motion, contact_frames_in, positive
from touchlab.pose import Pose
from touchlab.pose3d import position, sensor_axis
from touchlab.robot.base import RobotBackend
from touchlab.sensor.base import SensorBackend

MM = 1e-3


def backed_off(pose: Pose, distance: float) -> Pose:
    """``pose`` moved ``distance`` (m) back along its sensor axis (out of the surface)."""
    x, y, z = position(pose) + distance * sensor_axis(pose)
    return pose.moved(x=float(x), y=float(y), z=float(z))


def deepest(poses: list[Pose], start: Pose) -> int:
    """The index of the pose furthest from ``start`` into the surface (against ``start``'s sensor axis)."""
    axis, origin = sensor_axis(start), position(start)
    return int(np.argmax([float(np.dot(origin - position(p), axis)) for p in poses]))


class AxialTap(Motion):
    """From ``retract_mm`` back along the sensor axis in to the target pose over ``press_s``, hold it for
    ``dwell_frames`` frames (a lagging arm arrives), and back out; the contact is read at the deepest
    frame, with the ``contact_frames`` frames around it."""

    reaches_pose = True

    def __init__(self, retract_mm: float = 4.0, press_s: float = 0.3, dwell_frames: int = 2,
                 contact_frames: int = 3, name: str = "tap3d") -> None:
        self.name = name
        self.retract = positive("motion", "retract_mm", retract_mm) * MM
        self.press_s = positive("motion", "press_s", press_s)
        self.dwell_frames = int(positive("motion", "dwell_frames", dwell_frames, allow_zero=True))
        self.contact_frames = int(positive("motion", "contact_frames", contact_frames))

    def contact(self, robot: RobotBackend, sensor: SensorBackend, target: Pose, step: int) -> Contact:
        """A tap into ``target`` along its axis: the frames around the deepest one, reported there."""
        sensor.reset(seed=self.seed * 1_000_003 + step)
        start = backed_off(target, self.retract)
        robot.check(target)
        robot.move_to(start)
        frames, poses = [], []
        legs = [(target, self.press_s)] + [(target, 1.0 / robot.frame_rate)] * self.dwell_frames
        for goal, duration in legs:
            for _ in robot.move_linear(goal, duration):
                frames.append(sensor.read())
                poses.append(robot.frame_pose(sensor))
        robot.move_to(start)
        at = deepest(poses, start)
        lo = max(0, min(at - self.contact_frames // 2, len(frames) - self.contact_frames))
        kept = slice(lo, min(len(frames), lo + self.contact_frames))
        return Contact(np.stack(frames[kept]), poses[kept], at - lo)


class AxialSlide(Motion):
    """Lower along the sensor axis from ``retract_mm`` into the first target, then move from target to target
    in contact (``frames_per_move`` frames each and ``dwell_frames`` holding the target, so a lagging arm
    arrives; the last ``contact_frames`` perceived, reported at the last); :meth:`end` backs out along the axis."""

    reaches_pose = True

    def __init__(self, retract_mm: float = 4.0, frames_per_move: int = 5, dwell_frames: int = 2,
                 contact_frames: int = 2, name: str = "slide3d") -> None:
        self.name = name
        self.retract = positive("motion", "retract_mm", retract_mm) * MM
        self.dwell_frames = int(positive("motion", "dwell_frames", dwell_frames, allow_zero=True))
        self.frames_per_move = int(positive("motion", "frames_per_move", frames_per_move))
        frames = self.frames_per_move + self.dwell_frames
        self.contact_frames = contact_frames_in(contact_frames, frames, f"frames_per_move + dwell_frames = {frames}")
        self.in_contact = False

    def begin(self, robot: RobotBackend, sensor: SensorBackend, seed: int) -> None:
        super().begin(robot, sensor, seed)
        self.in_contact = False

    def contact(self, robot: RobotBackend, sensor: SensorBackend, target: Pose, step: int) -> Contact:
        """The first contact lowers into ``target``; later ones slide there in contact."""
        if not self.in_contact:
            sensor.reset(seed=self.seed)
            robot.check(target)
            robot.move_to(backed_off(target, self.retract))
            self.in_contact = True
        frames, poses = [], []
        legs = [(target, self.frames_per_move / robot.frame_rate)] + [(target, 1.0 / robot.frame_rate)] * self.dwell_frames
        for goal, duration in legs:
            for _ in robot.move_linear(goal, duration):
                frames.append(sensor.read())
                poses.append(robot.frame_pose(sensor))
        used = slice(len(frames) - self.contact_frames, len(frames))
        return Contact(np.stack(frames[used]), poses[used], self.contact_frames - 1)

    def end(self, robot: RobotBackend, sensor: SensorBackend) -> None:
        """Back out of contact along the sensor axis, if in contact."""
        if self.in_contact:
            self.in_contact = False
            robot.move_to(backed_off(robot.commanded_pose, self.retract))
            try:
                sensor.read()  # the skin lets go of the object
            except SafetyLimitError:  # stopped at a tilt the pad cannot represent: forget the contact instead
                sensor.reset()
