"""The pose policy interface: a 3-D contact's perceived pose in, the next contact's full 6-DoF pose out.

A :class:`PosePolicy` is a :class:`~touchlab.policy.base.Policy` (the ``policy`` plugin kind) whose
follow is :func:`touchlab.follow3d.follow3d`: it is handed a :class:`PoseObservation` (the perceived
pose relative to the surface or edge, the sensor pose it is relative to, the route's heading on a
surface) and returns a :class:`~touchlab.policy.base.Decision` whose target is the whole pose of the
next contact, its z included (a motion with ``reaches_pose`` goes there along the sensor axis).
"""
from __future__ import annotations

from abc import abstractmethod
from dataclasses import dataclass

import numpy as np

from touchlab.errors import TouchlabError
from touchlab.perception.base import PoseEstimate
from touchlab.policy.base import Decision, Observation, Policy
from touchlab.pose import Pose


@dataclass(frozen=True)
class PosePastStep:
    """An earlier contact of a 3-D run: the sensor pose, the pose estimate there, the decision taken."""

    pose: Pose
    estimate: PoseEstimate
    decision: Decision


@dataclass(frozen=True, eq=False)
class PoseObservation:
    """What a pose policy sees at contact ``step``: the perceived ``estimate`` (labels of touchlab.convention in
    m, rad), the ``pose`` it is relative to, the ``target`` the contact was aimed at, the earlier contacts,
    the route's ``follow_kind`` ("surface" or "edge") and, on a surface, ``heading``: the unit direction
    (work frame) from the sensor towards the route a step ahead (None on an edge: the edge gives the way)."""

    estimate: PoseEstimate
    pose: Pose
    follow_kind: str = "surface"
    target: Pose | None = None
    step: int = 0
    history: tuple[PosePastStep, ...] = ()
    heading: np.ndarray | None = None


class PosePolicy(Policy):
    """Plans the next 6-DoF contact on a 3-D surface or edge from the perceived pose at this one."""

    @abstractmethod
    def decide_pose(self, observation: PoseObservation) -> Decision:
        """The next contact (a full pose) for this observation; the 3-D follow calls this once per contact."""

    @property
    @abstractmethod
    def setpoint_depth(self) -> float:
        """The contact depth (m below the surface, along its normal) the policy holds; a 3-D follow starts there
        and reports the mean absolute depth error from it."""

    @property
    def setpoint_offset(self) -> float:
        """The offset across a 3-D edge (m, + = off the object) the policy holds. The base: 0, on the edge."""
        return 0.0

    @property
    def setpoint_yaw(self) -> float:
        """The yaw from a 3-D edge's normal (rad) the policy holds. The base: 0, along the normal."""
        return 0.0

    def decide(self, observation: Observation) -> Decision:
        """Refused: a pose policy follows a 3-D surface or edge, not a planar contour."""
        raise TouchlabError(f"policy={self.name} servos on a 3-D pose and follows a 3-D object (a SurfaceObject: "
                            "object=dome, ...); for a planar contour use policy=servo or policy=filtered")
