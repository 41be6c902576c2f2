"""The slide: lower into contact once, then move at constant depth, frames taken on the way."""
from __future__ import annotations

import copy

import numpy as np

from touchlab.errors import TouchlabError
from touchlab.motion.base import Contact, Motion, contact_frames_in, positive
from touchlab.pose import Pose
from touchlab.robot.base import RobotBackend
from touchlab.sensor.base import SensorBackend

MM = 1e-3


class Slide(Motion):
    """Lower ``drop_mm`` from ``start_above_mm`` into contact once, then move at constant depth.

    In a follow the first contact lowers into the object (the sensor is reset only then, so shear
    builds up across moves as it does when sliding); every later one slides to the target and
    perceives on the last ``contact_frames`` frames of the move, taken where the sensor now is
    (earlier frames lag behind it along the path). :meth:`end` lifts out of contact.
    """

    def __init__(self, start_above_mm: float = 1.5, drop_mm: float = 3.0, frames_per_move: int = 5,
                 contact_frames: int = 2, name: str = "slide") -> None:
        self.name = name
        self.start_above = positive("motion", "start_above_mm", start_above_mm, allow_zero=True) * MM
        self.drop = positive("motion", "drop_mm", drop_mm) * MM
        self.frames_per_move = int(positive("motion", "frames_per_move", frames_per_move))
        self.contact_frames = contact_frames_in(contact_frames, self.frames_per_move,
                                                f"frames_per_move={self.frames_per_move}")
        self.in_contact = False

    def begin(self, robot: RobotBackend, sensor: SensorBackend, seed: int) -> None:
        super().begin(robot, sensor, seed)
        self.in_contact = False

    def contact(self, robot: RobotBackend, sensor: SensorBackend, target: Pose, step: int) -> Contact:
        """The first contact lowers into the object at ``target``; later ones slide there at constant depth."""
        if not self.in_contact:
            sensor.reset(seed=self.seed)
            frame = self.start(robot, sensor, target)
            self.in_contact = True
            return Contact(frame[None], [robot.frame_pose(sensor)], 0)
        frames, poses = self._move(robot, sensor, target)
        used = slice(len(frames) - self.contact_frames, len(frames))
        return Contact(frames[used], poses[used], self.contact_frames - 1)

    def end(self, robot: RobotBackend, sensor: SensorBackend) -> None:
        """Lift out of contact, if in contact."""
        if self.in_contact:
            self.lift(robot, sensor)
            self.in_contact = False

    @property
    def contact_depth(self) -> float:
        """The pad tip's depth below the top while sliding (m)."""
        return self.drop - self.start_above

    def set_contact_depth(self, depth: float) -> None:
        """Slide ``depth`` below the top from the next move on (the move goes there on its way)."""
        self.drop = self.start_above + positive("motion", "contact depth (m)", depth)

    def deeper(self, offset: float) -> Slide:
        """A slide that drops ``offset`` further (the paper's Δ); the robot's depth limit still applies."""
        deeper = copy.copy(self)
        deeper.drop = self.drop + offset
        if deeper.drop - deeper.start_above <= 0:
            raise TouchlabError(f"depth_offset_mm={offset / MM:g} leaves the slide above the surface "
                                f"(drop {deeper.drop / MM:g} mm from {deeper.start_above / MM:g} mm above); "
                                "use a larger offset or motion.drop_mm")
        return deeper

    def start(self, robot: RobotBackend, sensor: SensorBackend, pose: Pose) -> np.ndarray:
        """Go above ``pose`` (its z is ignored) and lower into contact; returns the frame at the bottom."""
        top = pose.moved(z=robot.surface_z + self.start_above)
        bottom = top.moved(z=self._sliding_z(robot))
        robot.check(bottom)
        robot.move_to(top)
        for _ in robot.move_linear(bottom, self.frames_per_move / robot.frame_rate):
            frame = sensor.read()
        return frame

    def move(self, robot: RobotBackend, sensor: SensorBackend, target: Pose) -> np.ndarray:
        """Slide to ``target`` at the contact depth (its z is ignored): ``frames_per_move`` frames."""
        return self._move(robot, sensor, target)[0]

    def _move(self, robot: RobotBackend, sensor: SensorBackend, target: Pose) -> tuple[np.ndarray, list[Pose]]:
        """:meth:`move`'s frames and the pose each was taken at."""
        goal = target.moved(z=self._sliding_z(robot))
        frames, poses = [], []
        for _ in robot.move_linear(goal, self.frames_per_move / robot.frame_rate):
            frames.append(sensor.read())
            poses.append(robot.frame_pose(sensor))
        return np.stack(frames), poses

    def _sliding_z(self, robot: RobotBackend) -> float:
        """The pad's z while in contact: ``drop`` below ``start_above_mm`` over the surface."""
        return (robot.surface_z + self.start_above) - self.drop

    def lift(self, robot: RobotBackend, sensor: SensorBackend) -> None:
        """Rise back to ``start_above_mm`` above the surface (out of contact)."""
        robot.move_to(robot.commanded_pose.moved(z=robot.surface_z + self.start_above))
        sensor.read()
