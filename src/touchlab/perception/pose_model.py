"""A trained model's pose perception for 3-D servoing: every target of its task, in SI, with its uncertainty.

A ``surface_3d`` model gives ``pose_z``, ``pose_Rx``, ``pose_Ry``; an ``edge_5d`` one adds ``pose_x`` and
``pose_Rz``; shear targets (``shear_x`` …) come through the same way. Each contact's frames are
averaged, and the spread is a Gaussian head's σ (``model=cnn_gaussian``), an ensemble's members'
disagreement, or absent (not known).
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from touchlab.errors import TouchlabError
from touchlab.model.base import EdgePoseModel
from touchlab.perception.base import PoseEstimate, PosePerception
from touchlab.perception.model import contact_prediction, load_perception_model
from touchlab.pose import Pose

if TYPE_CHECKING:
    from touchlab.object.surface import SurfaceObject

#: A target's unit → the factor that brings it to SI (m, rad).
TO_SI = {"mm": 1e-3, "deg": math.pi / 180.0}


class ModelPosePerception(PosePerception):
    """A trained model's prediction of its task's targets, keyed by their label columns, in m and rad."""

    def __init__(self, model: EdgePoseModel, name: str = "pose_model") -> None:
        task = model.task
        unknown = [t.unit for t in task.targets if t.unit not in TO_SI]
        if unknown:
            raise TouchlabError(f"perception={name}: the model predicts {task.describe()}, whose units "
                                f"{', '.join(unknown)} have no SI factor; units are: {', '.join(TO_SI)}")
        self.model, self.name = model, name
        self.columns = task.columns
        self._scale = np.array([TO_SI[t.unit] for t in task.targets])

    @classmethod
    def from_paths(cls, model_path: Any = None, motion_model_path: Any = None, motion: str = "tap",
                   threads: int | None = None, surface: SurfaceObject | None = None, name: str = "pose_model",
                   device: str | None = "auto", precision: Any = 32,
                   translator_path: str | None = None) -> ModelPosePerception:
        """The model ``conf/perception/pose_model.yaml`` names (the job's ``model_path``, as the ``model``
        perception loads it: :func:`touchlab.perception.model.load_perception_model`); the followed ``surface``
        is not read (the model reads the frames)."""
        model = load_perception_model(model_path, motion_model_path, motion, threads, device, precision,
                                      translator_path)
        return cls(model, name=name)

    def __call__(self, frames: np.ndarray, pose: Pose) -> PoseEstimate:
        mean, std = contact_prediction(self.model, frames)
        values = dict(zip(self.columns, (float(v) for v in mean * self._scale)))
        spread = {} if std is None else dict(zip(self.columns, (float(s) for s in std * self._scale)))
        return PoseEstimate(values, spread)
