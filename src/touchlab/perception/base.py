"""The perception plugin interface: one contact's frames in, an edge pose estimate with its uncertainty out.

A perception's ``_target_`` (``conf/perception/*.yaml`` or a plugin package's) is called with the
option's own keys and the keyword ``contour``: the object's exact contour (ground truth, for an
oracle or a test double). An option takes job-wide settings by interpolation
(``conf/perception/model.yaml``: ``model_path: ${model_path}``). A :class:`PosePerception` (a 3-D
follow's, :func:`touchlab.follow_plugins.build_pose_perception`) is called with the keyword ``surface``
instead: the followed :class:`~touchlab.object.surface.SurfaceObject`.
"""
from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from touchlab.pose import Pose


@dataclass(frozen=True)
class EdgeEstimate:
    """An edge pose relative to the sensor: r (m, + = sensor off the object), θ = yaw − normal angle (rad);
    ``r_spread``, ``theta_spread``: the estimate's uncertainty as a standard deviation (m, rad; an
    ensemble's member spread), 0 when not known; ``z``: the perceived contact depth below the object's
    top (m, + = pressed in), NaN when the perception does not read it (a model without a ``z`` target)."""

    r: float
    theta: float
    r_spread: float = 0.0
    theta_spread: float = 0.0
    z: float = math.nan


@dataclass(frozen=True)
class PoseEstimate:
    """A contact's pose relative to the surface or 3-D edge, component by component, for pose-based servoing.

    ``values`` and ``spread`` are keyed by the task's label columns (``pose_z``, ``pose_Rx``, ``pose_Ry``,
    ``pose_x``, ``pose_Rz``, ``shear_x`` …) in the labels' convention (docs/conventions.md) but in SI
    units (m, rad); ``spread`` is each component's standard deviation (a Gaussian head's predicted σ,
    an ensemble's spread), absent or 0 when not known.
    """

    values: Mapping[str, float]
    spread: Mapping[str, float] = field(default_factory=dict)

    def get(self, column: str, default: float = 0.0) -> float:
        """The value of one component, ``default`` when the perception does not read it."""
        return float(self.values.get(column, default))

    def sigma(self, column: str) -> float:
        """The standard deviation of one component (0: not known)."""
        return float(self.spread.get(column, 0.0))


class PosePerception(ABC):
    """Reads the pose (and shear) of the contact from one contact's frames, for the 3-D servo."""

    name: str = "pose_perception"

    @abstractmethod
    def __call__(self, frames: np.ndarray, pose: Pose) -> PoseEstimate:
        """The contact pose relative to the sensor at ``pose`` from the contact's ``frames`` (``[n, H, W(, C)]``)."""


class Perception(ABC):
    """Reads the edge pose from one contact."""

    name: str = "perception"

    @abstractmethod
    def __call__(self, frames: np.ndarray, pose: Pose) -> EdgeEstimate:
        """The edge pose relative to the sensor at ``pose`` from the contact's ``frames`` (``[n, H, W(, C)]``)."""
