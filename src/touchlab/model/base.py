"""The model plugin interface shared by the CNNs and the probabilistic pin model."""
from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from touchlab.errors import TouchlabError
from touchlab.task import Task, task_of


class EdgePoseModel(ABC):
    """Anything that predicts pose from tactile images.

    ``predict`` takes uint8 images ``[N, H, W]`` (grey) or ``[N, H, W, C]`` (C colour channels) and
    returns ``[N, targets]`` float columns in the units of its task's targets (edge_2d, the default:
    r_mm, theta_deg, the units of the paper's figures). Torch models are trained by Lightning
    (``touchlab.training``); any other model is fitted by ``train`` through :meth:`fit`.
    """

    _task: Task | None = None

    @property
    def task(self) -> Task:
        """What the model predicts; a model built or saved without a task predicts edge_2d."""
        return task_of(self._task)

    @abstractmethod
    def predict(self, images: np.ndarray) -> np.ndarray:
        """Predicted targets of the model's task for each image, ``[N, targets]``."""

    def fit(self, images: np.ndarray, labels: np.ndarray, reference: np.ndarray | None = None) -> "EdgePoseModel":
        """Fit to training frames ``images`` (uint8, as ``predict`` takes them) and their task targets
        ``labels [N, targets]``; ``reference`` is the sensor's no-contact frame if the dataset has one.
        Returns the fitted model. A model that cannot be fitted this way says so."""
        raise TouchlabError(f"model {getattr(self, 'name', type(self).__name__)} cannot be fitted directly "
                            "(it declares no fit(images, labels, reference=)); choose a model that trains, "
                            "e.g. model=cnn_a")
