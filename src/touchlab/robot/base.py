"""The robot plugin interface: poses in the work frame, linear moves sampled at the frame rate."""
from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Iterator

import numpy as np

from touchlab.pose import Pose


class RobotBackend(ABC):
    """Moves the sensor. Use as a context manager so a real arm is always released."""

    frame_rate: float = 30.0
    #: Height (m, work frame) of the object top that taps and slides measure depth from; a real
    #: arm's plugin sets it from its calibration (the sim robot takes it from the object).
    surface_z: float = 0.0

    @property
    @abstractmethod
    def pose(self) -> Pose:
        """Current sensor pose in the work frame."""

    @abstractmethod
    def move_to(self, pose: Pose) -> None:
        """Go to ``pose`` (checked against the workspace and depth limits first)."""

    def move_linear(self, target: Pose, duration: float) -> Iterator[Pose]:
        """Move in a straight line over ``duration`` seconds, yielding the pose at each sensor frame.

        The whole path is checked before the first step, so an unsafe move is refused before
        the sensor moves at all.
        """
        start = self.pose
        steps = max(1, int(round(duration * self.frame_rate)))
        self.check(target)
        for k in range(1, steps + 1):
            pose = start.interpolate(target, k / steps)
            self.move_to(pose)
            yield pose

    def check(self, pose: Pose) -> None:
        """Raise ``SafetyLimitError`` if ``pose`` is outside the limits; the base accepts anything."""
        if not np.all(np.isfinite(pose.as_array())):
            from touchlab.errors import TouchlabError

            raise TouchlabError(f"pose has a non-finite coordinate: {pose}")

    def close(self) -> None:
        """Release the hardware (nothing to do in simulation)."""

    def __enter__(self) -> "RobotBackend":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
