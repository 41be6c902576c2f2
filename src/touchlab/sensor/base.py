"""The sensor plugin interface: one uint8 tactile image per read."""
from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np


class SensorBackend(ABC):
    """A tactile sensor. ``read`` returns the frame at the current pose; use as a context manager."""

    #: True for sensors that render a simulated scene: ``build_rig`` passes them the robot's ``world=``.
    needs_world: ClassVar[bool] = False
    #: Time (s) the last frame was taken, on the clock the robot's ``pose_at`` reads; NaN when the
    #: frame is taken at the robot's current pose (simulation), so it is paired with ``robot.pose``.
    last_timestamp: float = float("nan")

    @property
    @abstractmethod
    def image_shape(self) -> tuple[int, int]:
        """(height, width) of every frame."""

    @abstractmethod
    def read(self) -> np.ndarray:
        """One frame, uint8 of shape ``image_shape``."""

    def reset(self, seed: int | None = None) -> None:
        """Forget contact history (shear) and reseed noise; ``seed=None`` keeps the current stream."""

    def close(self) -> None:
        """Release the device."""

    def __enter__(self) -> "SensorBackend":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
