"""The tap: from above the surface straight down into the object and back up, frames all the way.

Collect presses each tap to its drawn depth (:meth:`Tap.record`); a follow taps at every target and
perceives on the frames around the deepest one (:meth:`Tap.contact`).
"""
from __future__ import annotations

import copy
import numpy as np

from touchlab.errors import TouchlabError
from touchlab.motion.base import Contact, Motion, Recording, positive
from touchlab.motion.frames import peak_frames, peak_window, rms_change
from touchlab.pose import Pose
from touchlab.robot.base import RobotBackend
from touchlab.sensor.base import SensorBackend
from touchlab.validate import check_number

MM = 1e-3


class Tap(Motion):
    """From ``start_above_mm`` above the surface straight down ``depth_mm`` and back up over ``duration_s``.

    A tap with a shear perturbation presses at the contact pose minus the shear, slides by the
    shear to the contact pose over ``shear_duration_s`` (taking frames), and then lifts.

    In a follow each contact is a fresh tap (sensor reset: no shear history) whose
    ``contact_frames`` frames around the peak are perceived; with ``early_stop`` the frames end as
    soon as that window is complete (``run``'s ``stop_after_peak``): the same frames, without
    rendering the lift.
    """

    def __init__(self, start_above_mm: float = 1.5, depth_mm: float = 5.0, duration_s: float = 0.7,
                 shear_duration_s: float = 0.3, contact_frames: int = 7, early_stop: bool = True,
                 name: str = "tap") -> None:
        self.name = name
        self.start_above = positive("motion", "start_above_mm", start_above_mm, allow_zero=True) * MM
        self.depth = positive("motion", "depth_mm", depth_mm) * MM
        self.duration = positive("motion", "duration_s", duration_s)
        self.shear_duration = positive("motion", "shear_duration_s", shear_duration_s)
        self.contact_frames = int(check_number("motion key contact_frames", contact_frames, 1, integer=True))
        self.early_stop = bool(early_stop)

    def contact(self, robot: RobotBackend, sensor: SensorBackend, target: Pose, step: int) -> Contact:
        """A tap at ``target``: the ``contact_frames`` frames around the peak, reported at the peak (deepest) frame."""
        keep = self.contact_frames
        sensor.reset(seed=self.seed * 1_000_003 + step)
        result = self.run(robot, sensor, target, stop_after_peak=keep - 1 - keep // 2 if self.early_stop else None)
        _, peak = peak_frames(result.frames, keep, return_peak=True)
        window = peak_window(peak, keep, len(result.frames))
        return Contact(result.frames[window], result.poses[window], peak - window.start)

    @property
    def contact_depth(self) -> float:
        """The pad tip's depth below the top at the bottom of each tap (m)."""
        return self.depth - self.start_above

    def set_contact_depth(self, depth: float) -> None:
        """Tap ``depth`` below the top from now on, starting where the taps start (``start_above_mm``)."""
        travel = self.start_above + positive("motion", "contact depth (m)", depth)
        if travel <= 0:
            raise TouchlabError(f"a contact depth of {depth / MM:g} mm is above where the tap starts "
                                f"({-self.start_above / MM:g} mm below the top)")
        self.depth = travel

    def deeper(self, offset: float) -> Tap:
        """A tap starting ``offset`` lower (the paper's Δ: it may start below the surface); the robot's depth
        limit still applies."""
        deeper = copy.copy(self)
        deeper.start_above = self.start_above - offset
        if deeper.depth - deeper.start_above <= 0:
            raise TouchlabError(f"depth_offset_mm={offset / MM:g} leaves the tap above the surface "
                                f"(start {deeper.start_above / MM:g} mm above, down {deeper.depth / MM:g} mm); "
                                "use a larger offset or a deeper tap (motion.depth_mm)")
        return deeper

    def record(self, robot: RobotBackend, sensor: SensorBackend, target: Pose, depth: float | None = None,
               shear: Pose | None = None) -> Recording:
        """One whole tap at ``target`` (:meth:`run` to the end): every frame down and up, read at the bottom."""
        return self.run(robot, sensor, target, depth=depth, shear=shear)

    def legs(self, robot: RobotBackend, contact: Pose, depth: float | None = None,
             shear: Pose | None = None) -> tuple[Pose, Pose, list[tuple[Pose, float]]]:
        """A tap's plan at ``contact`` (``depth`` and ``shear`` as :meth:`run` takes them): the top, the start
        over the first press and the legs ``(target, duration s)`` down, across (a shear) and back up; the press
        and the bottom are checked against the robot's limits."""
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
        return top, start, legs

    def run(self, robot: RobotBackend, sensor: SensorBackend, contact: Pose,
            stop_after_peak: int | None = None, depth: float | None = None,
            shear: Pose | None = None) -> Recording:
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
        top, start, legs = self.legs(robot, contact, depth, shear)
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
                    return Recording(np.stack(frames), poses, read_index)
        return Recording(np.stack(frames), poses, read_index)
