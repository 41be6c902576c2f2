"""The perception plugin interface: one contact's frames in, an edge pose estimate with its uncertainty out.

A perception's ``_target_`` (``conf/perception/*.yaml`` or a plugin package's) is called with the
option's own keys and the keyword ``contour``: the object's exact contour (ground truth, for an
oracle or a test double). An option takes job-wide settings by interpolation
(``conf/perception/model.yaml``: ``model_path: ${model_path}``).
"""
from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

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


class Perception(ABC):
    """Reads the edge pose from one contact."""

    name: str = "perception"

    @abstractmethod
    def __call__(self, frames: np.ndarray, pose: Pose) -> EdgeEstimate:
        """The edge pose relative to the sensor at ``pose`` from the contact's ``frames`` (``[n, H, W(, C)]``)."""
