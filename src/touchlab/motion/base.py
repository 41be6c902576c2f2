"""The motion plugin interface: how the sensor makes one contact at a target pose.

A motion (``conf/motion/*.yaml``, or a plugin package's) is what a follow does at each target the
policy picks: it moves the robot, reads the sensor and returns the frames perception reads with the
pose each was taken at. Depths and heights are measured from the object's top surface
(``robot.surface_z``); a target supplies x, y, roll, pitch and yaw, and its z is the motion's to set.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from touchlab.errors import TouchlabError
from touchlab.pose import Pose
from touchlab.robot.base import RobotBackend
from touchlab.sensor.base import SensorBackend
from touchlab.validate import check_number


def positive(kind: str, key: str, value: float, allow_zero: bool = False) -> float:
    """``value`` as a float, positive (or ≥ 0), else an error naming the key."""
    return check_number(f"{kind} key {key}", value, 0, open_lo=not allow_zero)


def contact_frames_in(value: float, frames: int, bound: str) -> int:
    """A motion's ``contact_frames`` as an integer in [1, ``frames``], else an error naming the key and the bound
    (``bound``: how the motion's keys make ``frames``, e.g. ``frames_per_move=5``)."""
    if value != int(value) or not 1 <= int(value) <= frames:
        raise TouchlabError(f"motion key contact_frames={value!r} must be an integer in [1, {bound}]")
    return int(value)


@dataclass(frozen=True)
class Contact:
    """One contact's frames for perception (``[n, H, W]`` or ``[n, H, W, C]``), the sensor pose of each
    (``robot.frame_pose``) and ``at``: the frame whose pose the contact reports (a tap's deepest, a
    slide's last), the pose the perceived edge estimate is relative to."""

    frames: np.ndarray
    poses: list[Pose]
    at: int

    def __post_init__(self) -> None:
        if len(self.frames) != len(self.poses) or not 0 <= self.at < len(self.poses):
            raise TouchlabError(f"a contact needs one pose per frame and `at` among them: {len(self.frames)} "
                                f"frames, {len(self.poses)} poses, at={self.at}")

    @property
    def pose(self) -> Pose:
        """Where the sensor was at the contact (the pose of frame ``at``)."""
        return self.poses[self.at]


@dataclass(frozen=True)
class Recording:
    """Every frame of one labelled contact (``[n, H, W]`` or ``[n, H, W, C]`` uint8), the pose each was taken
    at (``robot.frame_pose``), and ``read_index``: the frame taken at the pose the contact was aimed at
    (a tap's bottom, after its shear slide when there is one), whose label a dataset records."""

    frames: np.ndarray
    poses: list[Pose]
    read_index: int = 0


class Motion(ABC):
    """A motion primitive: given the robot, the sensor and a target pose, make contact and return the frames.

    A follow calls :meth:`begin` once, :meth:`contact` at every target, and :meth:`end` when it
    stops (also after an error), so a motion that stays in contact between targets (a slide) keeps
    its state between calls and lifts in :meth:`end`. ``collect``, ``calibrate`` and ``show`` call
    :meth:`record` once per labelled contact; the base makes it one whole contact run.
    """

    name: str = "motion"
    seed: int = 0
    #: True for a motion that makes contact at the target's whole pose (its z too), approaching along the
    #: sensor axis (``motion=tap3d``, ``slide3d``): what a pose servo on a 3-D object needs. The base: False.
    reaches_pose: ClassVar[bool] = False

    def begin(self, robot: RobotBackend, sensor: SensorBackend, seed: int) -> None:
        """Start a run; ``seed`` is the run's sensor-noise seed. The base only remembers it."""
        self.seed = int(seed)

    @abstractmethod
    def contact(self, robot: RobotBackend, sensor: SensorBackend, target: Pose, step: int) -> Contact:
        """Make contact ``step`` (0, 1, ...) of the run at ``target`` (its z ignored): the frames and their poses.

        Raises :class:`~touchlab.errors.SafetyLimitError` if the robot refuses a move.
        """

    def end(self, robot: RobotBackend, sensor: SensorBackend) -> None:
        """Finish the run (e.g. lift out of contact); the base has nothing to do."""

    def record(self, robot: RobotBackend, sensor: SensorBackend, target: Pose, depth: float | None = None,
               shear: Pose | None = None) -> Recording:
        """One labelled contact at ``target`` (its z ignored) for a dataset: every frame and its pose.

        ``depth`` (m below the top; None: the motion's own) is where the contact presses;
        ``shear`` a work-frame offset (x, y, z, roll, pitch, yaw) to slide through in contact. The
        sensor is not reset here: the caller decides when contact history and noise restart. The
        base sets the depth with :meth:`set_contact_depth`, runs :meth:`begin`, one :meth:`contact`
        and :meth:`end`, and records that contact's frames (read at its ``at``); it refuses a shear.
        """
        if shear is not None:
            raise TouchlabError(f"motion={self.name} cannot slide through a shear perturbation; collect with a "
                                "task without shear or with motion=tap")
        if depth is not None:
            self.set_contact_depth(depth)
        self.begin(robot, sensor, self.seed)
        try:
            made = self.contact(robot, sensor, target, 0)
        finally:
            self.end(robot, sensor)
        return Recording(made.frames, made.poses, made.at)

    @property
    def contact_depth(self) -> float | None:
        """How deep (m) below the object's top the next contact presses the pad tip, None for a motion
        without a contact depth (the base)."""
        return None

    def set_contact_depth(self, depth: float) -> None:
        """Press the following contacts ``depth`` metres below the top (a policy holding the contact depth,
        :attr:`~touchlab.policy.base.Decision.depth`); the base has no depth to set."""
        raise TouchlabError(f"motion={self.name} has no contact depth to set; use a policy that does not "
                            "hold the depth (e.g. policy.hold_depth=false)")

    def deeper(self, offset: float) -> Motion:
        """A copy whose contact is ``offset`` metres deeper (+) or shallower (−) (the paper's Δ).

        The base supports only 0 (and returns itself); a motion with a contact depth overrides this.
        """
        if offset == 0:
            return self
        raise TouchlabError(f"motion={self.name} has no contact depth to offset; use depth_offset_mm=0")
