"""The model plugin interface shared by the CNNs and the probabilistic pin model."""
from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np


class EdgePoseModel(ABC):
    """Anything that predicts edge pose from tactile images.

    ``predict`` takes uint8 images ``[N, H, W]`` and returns ``[N, 2]`` float columns
    (r_mm, theta_deg), the units of the dataset labels and the paper's figures.
    """

    @abstractmethod
    def predict(self, images: np.ndarray) -> np.ndarray:
        """Predicted (r_mm, theta_deg) for each image."""
