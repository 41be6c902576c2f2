"""The oracle perception: the true edge pose from the exact contour, to check geometry and metrics without a CNN."""
from __future__ import annotations

import numpy as np

from touchlab.contour import Contour
from touchlab.perception.base import EdgeEstimate, Perception
from touchlab.pose import Pose, wrap_angle


def edge_truth(contour: Contour, pose: Pose) -> tuple[int, EdgeEstimate]:
    """Nearest contour index and the true edge pose of a sensor at ``pose`` (what a perfect model predicts)."""
    idx, offset = contour.nearest(pose.xy)
    index = int(idx[0])
    return index, EdgeEstimate(float(offset[0]), wrap_angle(pose.yaw - contour.normal_angle(index)))


class OraclePerception(Perception):
    """The true edge pose from the nearest point of the exact contour; the frames are not read."""

    def __init__(self, contour: Contour, name: str = "oracle") -> None:
        self.contour, self.name = contour, name

    def __call__(self, frames: np.ndarray, pose: Pose) -> EdgeEstimate:
        return edge_truth(self.contour, pose)[1]
