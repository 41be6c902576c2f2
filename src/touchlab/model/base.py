"""The model plugin interface shared by the CNNs and the probabilistic pin model."""
from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from touchlab.task import Task, task_of


class EdgePoseModel(ABC):
    """Anything that predicts pose from tactile images.

    ``predict`` takes uint8 images ``[N, H, W]`` and returns ``[N, targets]`` float columns in the
    units of its task's targets (edge_2d, the default: r_mm, theta_deg, the units of the paper's figures).
    """

    _task: Task | None = None

    @property
    def task(self) -> Task:
        """What the model predicts; a model built or saved without a task predicts edge_2d."""
        return task_of(self._task)

    @abstractmethod
    def predict(self, images: np.ndarray) -> np.ndarray:
        """Predicted targets of the model's task for each image, ``[N, targets]``."""
