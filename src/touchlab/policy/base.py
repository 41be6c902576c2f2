"""The policy plugin interface: a prediction in, an action relative to the edge out."""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass


@dataclass(frozen=True)
class Action:
    """A move in the sensor's edge frame: radial (m, + = off the object), turn (rad), tangential step (m)."""

    dr: float
    dtheta: float
    de: float


class Policy(ABC):
    """Plans the next contact from the predicted edge pose (r in metres, θ in radians)."""

    @abstractmethod
    def act(self, r: float, theta: float) -> Action:
        """Action for one prediction."""

    def reset(self) -> None:
        """Forget any state between runs."""
