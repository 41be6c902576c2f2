"""The model plugin interface shared by the CNNs, the probabilistic pin model and ensembles of them.

Everything ``train``, ``evaluate`` and the device placement need of a model is a method here, so a
model from outside touchlab (a subclass registered as a ``model`` option) trains, saves, loads,
predicts and ensembles without a change to the core.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, ClassVar, Protocol

import numpy as np

from touchlab.errors import TouchlabError
from touchlab.task import Task, task_of

if TYPE_CHECKING:
    import torch

    from touchlab.model.cnn import TorchEdgePoseModel
    from touchlab.model.reading_correction import ReadingCorrection


class Fitter(Protocol):
    """How ``train`` fits a model; :meth:`EdgePoseModel.fit_with` picks the way that suits the model."""

    def fit_frames(self, model: EdgePoseModel) -> tuple[EdgePoseModel, dict[str, float]]:
        """Fit with :meth:`EdgePoseModel.fit` on the training frames; the model and its validation metrics."""

    def fit_network(self, model: TorchEdgePoseModel) -> tuple[EdgePoseModel, dict[str, float]]:
        """Train a torch network with Lightning; the model with its best weights and its metrics."""


class EdgePoseModel(ABC):
    """Anything that predicts pose from tactile images.

    ``predict`` takes uint8 images ``[N, H, W]`` (grey) or ``[N, H, W, C]`` (C colour channels) and
    returns ``[N, targets]`` float columns in the units of its task's targets (edge_2d, the default:
    r_mm, theta_deg, the units of the paper's figures). Torch models are trained by Lightning
    (``touchlab.training``); any other model is fitted by ``train`` through :meth:`fit`.
    """

    _task: Task | None = None
    #: Whether its training keeps checkpoints that ``resume=true`` continues from (a torch network's does).
    resumable: ClassVar[bool] = False
    #: Whether it takes ``in_channels`` and so reads colour frames; ``train`` sets it from the dataset.
    reads_colour: ClassVar[bool] = False
    #: The correction its predictions pass through (:meth:`correct_readings`); None: none.
    reading_correction: ReadingCorrection | None = None

    @property
    def task(self) -> Task:
        """What the model predicts; a model built or saved without a task predicts edge_2d."""
        return task_of(self._task)

    @property
    def members(self) -> list[EdgePoseModel]:
        """The models whose predictions it combines: itself, unless it is an ensemble."""
        return [self]

    @abstractmethod
    def predict(self, images: np.ndarray) -> np.ndarray:
        """Predicted targets of the model's task for each image, ``[N, targets]``."""

    @property
    def has_std(self) -> bool:
        """Whether :meth:`predict_with_std` gives each prediction its own standard deviation (a Gaussian
        head, ``model.head=gaussian``, or an ensemble of them)."""
        return False

    def predict_with_std(self, images: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The predicted targets and each one's standard deviation, both ``[N, targets]`` in the targets' units;
        only a model whose :attr:`has_std` is true can."""
        raise TouchlabError(f"model {self._label()} predicts no standard deviation; train one with a Gaussian "
                            "head (model=cnn_gaussian, or model.head=gaussian on a CNN)")

    def predict_members(self, images: np.ndarray) -> np.ndarray:
        """Each member's predictions, ``[members, N, targets]`` (one member unless it is an ensemble)."""
        return np.asarray(self.predict(images), dtype=np.float64)[None]

    def fit(self, images: np.ndarray, labels: np.ndarray, reference: np.ndarray | None = None) -> "EdgePoseModel":
        """Fit to training frames ``images`` (uint8, as ``predict`` takes them) and their task targets
        ``labels [N, targets]``; ``reference`` is the sensor's no-contact frame if the dataset has one.
        Returns the fitted model. A model that cannot be fitted this way says so."""
        raise TouchlabError(f"model {self._label()} cannot be fitted directly "
                            "(it declares no fit(images, labels, reference=)); choose a model that trains, "
                            "e.g. model=cnn_a")

    def fit_with(self, fitter: Fitter) -> tuple[EdgePoseModel, dict[str, float]]:
        """Fit it the way that suits it: by default :meth:`fit` on the training frames."""
        return fitter.fit_frames(self)

    def start_from(self, source: EdgePoseModel) -> None:
        """Start training from ``source``'s learned state (``init_from``); only a torch network can."""
        raise TouchlabError(f"only torch models start from saved weights, and {self._label()} is not one")

    def place(self, device: torch.device, precision: str) -> None:
        """Predict on ``device`` in ``precision`` (``touchlab.device``); a model that is not a torch network
        predicts on the CPU, as here."""

    def adapt_statistics(self, images: np.ndarray, batch_size: int = 256) -> list[dict[str, float]]:
        """Re-estimate the feature statistics it normalises by on unlabelled ``images`` of another sensor
        (a torch network's batch norm: AdaBN); how far each layer's moved. A model with no such
        statistics has none to adapt and says so."""
        raise TouchlabError(f"model {self._label()} keeps no batch statistics to re-estimate (only a torch network "
                            "with batch norm does, e.g. model=cnn_real); adapt such a model instead")

    def correct_readings(self, correction: ReadingCorrection | None) -> None:
        """Map every later prediction through ``correction`` (fitted on a new sensor's labelled taps,
        :mod:`touchlab.model.reading_correction`; None removes it), kept in its model file. A model that
        cannot keep one says so."""
        raise TouchlabError(f"model {self._label()} cannot keep a reading correction (a single torch network can, "
                            "e.g. model=cnn_real); correct each member of an ensemble on its own")

    def state_dict(self) -> Mapping[str, Any]:
        """What the model learned, as arrays or tensors by name: what its model file keeps."""
        raise TouchlabError(f"{self._label()} cannot be saved: a model must return what it learned from "
                            "state_dict() (arrays by name) and take it back in load_state_dict(state)")

    def load_state_dict(self, state: Mapping[str, Any]) -> Any:
        """Take back what :meth:`state_dict` returned (on a model built from the same option)."""
        raise TouchlabError(f"{self._label()} cannot be loaded: it has no load_state_dict(state)")

    def restore(self, state: Mapping[str, Any]) -> None:
        """Take back a saved :meth:`state_dict` and be ready to predict."""
        self.load_state_dict(state)

    def _label(self) -> str:
        name = self.__dict__.get("name")
        return str(name) if name else type(self).__name__
