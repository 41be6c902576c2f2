"""The policy plugin interface: one contact's observation in, the next contact's target pose out.

The follow loop knows nothing of a policy's geometry or keys: it hands :meth:`Policy.decide` an
:class:`Observation` (the edge estimate with its uncertainty, the pose it is relative to, the run's
earlier contacts) and makes the next contact where the :class:`Decision` says. What the loop needs to
size a run comes through :attr:`Policy.nominal_step` and :attr:`Policy.setpoint_r`.
"""
from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

from touchlab.errors import TouchlabError
from touchlab.perception.base import EdgeEstimate
from touchlab.pose import Pose


@dataclass(frozen=True)
class Action:
    """A move in the sensor's edge frame: radial (m, + = off the object), turn (rad), tangential step (m)."""

    dr: float
    dtheta: float
    de: float


@dataclass(frozen=True)
class Decision:
    """A policy's answer at one contact: where to make the next contact, and for the record the move as an
    :class:`Action` in the predicted edge frame (None for a policy that does not think in that frame);
    ``depth``: how deep below the object's top (m) to press from the next contact on (None: the motion's
    depth stays as it is; a motion without a contact depth refuses any other value)."""

    target: Pose
    action: Action | None = None
    depth: float | None = None


@dataclass(frozen=True)
class PastStep:
    """An earlier contact of the run as the policy saw it: the sensor pose, the estimate, the decision taken."""

    pose: Pose
    estimate: EdgeEstimate
    decision: Decision


@dataclass(frozen=True)
class Observation:
    """What a policy sees at contact ``step``: the perceived ``estimate`` (r, θ and their spread: the
    uncertainty), the ``pose`` the sensor was at (the estimate is relative to it), the ``target`` the
    contact was aimed at (the previous decision's; None: ``pose``) and the run's earlier contacts,
    oldest first. ``pose`` may be None for a policy asked only for its action (no target to plan).
    ``depth``: how deep below the top (m) the motion pressed for this contact, and ``depth_setpoint``
    the depth it was configured with before any offset (the depth its model was trained at); both None
    for a motion without a contact depth."""

    estimate: EdgeEstimate
    pose: Pose | None = None
    target: Pose | None = None
    step: int = 0
    history: tuple[PastStep, ...] = ()
    depth: float | None = None
    depth_setpoint: float | None = None

    @property
    def r(self) -> float:
        return self.estimate.r

    @property
    def theta(self) -> float:
        return self.estimate.theta

    @property
    def r_spread(self) -> float:
        return self.estimate.r_spread

    @property
    def theta_spread(self) -> float:
        return self.estimate.theta_spread


def check_step_mm(name: str, step_mm: float) -> None:
    """Refuse a planar policy's ``step_mm`` unless finite and positive, naming the policy and the key."""
    if not math.isfinite(step_mm) or step_mm <= 0:
        raise TouchlabError(f"policy {name}: step_mm={step_mm!r} must be positive (the paper uses 3)")


class Policy(ABC):
    """Plans the next contact from what perception reported at this one."""

    name: str = "policy"

    @abstractmethod
    def decide(self, observation: Observation) -> Decision:
        """The next contact for this observation; the follow loop calls this once per contact."""

    @property
    @abstractmethod
    def nominal_step(self) -> float:
        """How far (m) one contact nominally advances along the contour: the follow sizes its default step
        limit (``max_steps=null``) and the window in which it tracks the followed contour point by it."""

    @property
    def contacts_per_step(self) -> int:
        """The most contacts the policy makes per step along the contour (a re-tap is a contact without a
        step): the follow's default step limit is that many times its steps. The base: 1."""
        return 1

    @property
    def setpoint_r(self) -> float:
        """The radial offset (m, + = off the object) the policy holds; the follow reports the mean absolute
        true offset from it (``mae_r_from_setpoint_mm``). The base: 0, on the edge."""
        return 0.0

    def reset(self) -> None:
        """Forget any state between runs."""
