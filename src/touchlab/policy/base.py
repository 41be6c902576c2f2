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


@dataclass(frozen=True)
class Observation:
    """What perception reports at one contact: r (m), θ (rad) and their spread over ensemble members (0 = unknown)."""

    r: float
    theta: float
    r_spread: float = 0.0
    theta_spread: float = 0.0


class Policy(ABC):
    """Plans the next contact from the predicted edge pose (r in metres, θ in radians)."""

    @abstractmethod
    def act(self, r: float, theta: float) -> Action:
        """Action for one prediction."""

    def decide(self, observation: Observation) -> Action:
        """Action for one contact's observation; the follow loop calls this. By default only the point
        estimate counts (:meth:`act`); a policy that weighs uncertainty or keeps a history overrides it."""
        return self.act(observation.r, observation.theta)

    def reset(self) -> None:
        """Forget any state between runs."""
