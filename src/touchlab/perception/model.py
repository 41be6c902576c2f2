"""A trained model's edge perception: r and θ averaged over a contact's frames, with their spread (a Gaussian
head's σ, or an ensemble's members')."""
from __future__ import annotations

import math
from typing import Any

import numpy as np
from omegaconf import ListConfig

from touchlab.contour import Contour
from touchlab.errors import TouchlabError
from touchlab.model.base import EdgePoseModel
from touchlab.model.ensemble import combine_members, mixture
from touchlab.perception.base import EdgeEstimate, Perception
from touchlab.pose import Pose

MM = 1e-3


def model_location(model_path: Any, motion_model_path: Any, motion: str) -> str | list[str]:
    """``model_path`` if set, else the motion's own (``model_path_tap``: cnn_a, ``model_path_slide``: cnn_b);
    a list of paths is an ensemble."""
    key = f"model_path_{motion}"
    for value in (model_path, motion_model_path):
        if value:
            return [str(v) for v in value] if isinstance(value, ListConfig | list | tuple) else str(value)
    raise TouchlabError(f"perception=model needs a trained model: pass model_path=PATH (or {key}=PATH; "
                        "the model.pt `touchlab train` printed, or runs:/RUN_ID/model/model.pt), "
                        "or use perception=oracle")


def load_perception_model(model_path: Any = None, motion_model_path: Any = None, motion: str = "tap",
                          threads: int | None = None, device: str | None = "auto", precision: Any = 32,
                          translator_path: str | None = None) -> EdgePoseModel:
    """The model at :func:`model_location`, predicting with ``threads`` torch threads if set, on ``device`` at
    ``precision`` (touchlab.device), on the frames the translator at ``translator_path`` makes (none: as read)."""
    from touchlab.device import place_model
    from touchlab.model.store import load_model
    from touchlab.translation.translated import with_translator

    location = model_location(model_path, motion_model_path, motion)
    if threads:
        import torch

        torch.set_num_threads(int(threads))
    return place_model(with_translator(load_model(location), translator_path), device, precision)


def contact_prediction(model: EdgePoseModel, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """One contact's prediction of every target (task units) and its standard deviation: a Gaussian head's
    mixed over the frames (mean σ² plus the frames' spread), else an ensemble's spread of its members' contact
    means, else None (not known)."""
    task = model.task
    if model.has_std:
        mean, std = model.predict_with_std(frames)
        mean, std = mixture(mean[:, None, :], std[:, None, :], task)
        return mean[0], std[0]
    if len(model.members) == 1:
        return combine_members(np.asarray(model.predict(frames), dtype=float)[:, None, :], task)[0], None
    per_member = np.stack([combine_members(m[:, None, :], task) for m in model.predict_members(frames)])
    mean, std = mixture(per_member, np.zeros_like(per_member), task)
    return mean[0], std[0]


class ModelPerception(Perception):
    """A trained model's prediction of r and θ, averaged over the frames of one contact.

    Any model whose task predicts ``r`` (mm) and ``theta`` (deg) serves (edge_2d, edge_3d, edge_5d);
    a ``z`` target (mm, edge_3d) is reported as the contact depth, other targets are ignored. The
    spreads of r and θ are a Gaussian head's σ (``model.head=gaussian``; an ensemble of them adds its
    members' disagreement), else an ensemble's members' spread of the contact's r and θ (each member
    averaged over the frames first), else 0: the uncertainty a policy or filter may weigh
    (:func:`contact_prediction`).
    """

    def __init__(self, model: EdgePoseModel, name: str = "model") -> None:
        task = model.task
        units = {t.name: t.unit for t in task.targets}
        if units.get("r") != "mm" or units.get("theta") != "deg":
            raise TouchlabError(f"following a contour needs a model that predicts r (mm) and theta (deg); this one "
                                f"predicts {task.describe()}; train one with task=edge_2d (or edge_3d, edge_5d)")
        self.model, self.name = model, name
        self._columns = [task.keys.index("r_mm"), task.keys.index("theta_deg")]
        self._z_column = task.keys.index("z_mm") if units.get("z") == "mm" else None

    @classmethod
    def from_paths(cls, model_path: Any = None, motion_model_path: Any = None, motion: str = "tap",
                   threads: int | None = None, contour: Contour | None = None, name: str = "model",
                   device: str | None = "auto", precision: Any = 32,
                   translator_path: str | None = None) -> ModelPerception:
        """The model at :func:`model_location` (``conf/perception/model.yaml`` takes the follow job's keys),
        predicting with ``threads`` torch threads if set, on ``device`` at ``precision`` (touchlab.device),
        on the frames the translator at ``translator_path`` makes of each contact's (none: the frames as read);
        ``contour`` (every perception's keyword) is not needed."""
        model = load_perception_model(model_path, motion_model_path, motion, threads, device, precision,
                                      translator_path)
        return cls(model, name=name)

    def __call__(self, frames: np.ndarray, pose: Pose) -> EdgeEstimate:
        mean, std = contact_prediction(self.model, frames)
        r_mm, theta_deg = mean[self._columns]
        if std is None:
            return EdgeEstimate(r_mm * MM, math.radians(theta_deg), z=self._depth(mean))
        r_std, theta_std = std[self._columns]
        return EdgeEstimate(r_mm * MM, math.radians(theta_deg), float(r_std * MM), math.radians(theta_std),
                            z=self._depth(mean))

    def _depth(self, mean: np.ndarray) -> float:
        """The contact depth (m) from a contact's mean prediction, NaN for a model without a ``z`` target."""
        return math.nan if self._z_column is None else float(mean[self._z_column]) * MM
