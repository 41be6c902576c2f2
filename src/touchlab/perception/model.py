"""A trained model's edge perception: r and θ averaged over a contact's frames, with an ensemble's spread."""
from __future__ import annotations

import math
from typing import Any

import numpy as np
from omegaconf import ListConfig

from touchlab.contour import Contour
from touchlab.errors import TouchlabError
from touchlab.model.base import EdgePoseModel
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


class ModelPerception(Perception):
    """A trained model's prediction of r and θ, averaged over the frames of one contact.

    Any model whose task predicts ``r`` (mm) and ``theta`` (deg) serves (edge_2d, edge_3d, edge_5d);
    a ``z`` target (mm, edge_3d) is reported as the contact depth, other targets are ignored. An
    ensemble also reports its members' spread of the contact's r and θ (each member averaged over the
    frames first), the uncertainty a policy may weigh.
    """

    def __init__(self, model: EdgePoseModel, name: str = "model") -> None:
        from touchlab.model.ensemble import combine_members

        task = model.task
        units = {t.name: t.unit for t in task.targets}
        if units.get("r") != "mm" or units.get("theta") != "deg":
            raise TouchlabError(f"following a contour needs a model that predicts r (mm) and theta (deg); this one "
                                f"predicts {task.describe()}; train one with task=edge_2d (or edge_3d, edge_5d)")
        self.model, self.name = model, name
        self._columns = [task.keys.index("r_mm"), task.keys.index("theta_deg")]
        self._z_column = task.keys.index("z_mm") if units.get("z") == "mm" else None
        self._mean = lambda pred: combine_members(pred[:, None, :], task)[0]

    @classmethod
    def from_paths(cls, model_path: Any = None, motion_model_path: Any = None, motion: str = "tap",
                   threads: int | None = None, contour: Contour | None = None, name: str = "model",
                   device: str | None = "auto", precision: Any = 32,
                   translator_path: str | None = None) -> ModelPerception:
        """The model at :func:`model_location` (``conf/perception/model.yaml`` takes the follow job's keys),
        predicting with ``threads`` torch threads if set, on ``device`` at ``precision`` (touchlab.device),
        on the frames the translator at ``translator_path`` makes of each contact's (none: the frames as read);
        ``contour`` (every perception's keyword) is not needed."""
        from touchlab.device import place_model
        from touchlab.model.store import load_model
        from touchlab.translation.translated import with_translator

        location = model_location(model_path, motion_model_path, motion)
        if threads:
            import torch

            torch.set_num_threads(int(threads))
        return cls(place_model(with_translator(load_model(location), translator_path), device, precision), name=name)

    def __call__(self, frames: np.ndarray, pose: Pose) -> EdgeEstimate:
        if len(self.model.members) == 1:
            mean = self._mean(np.asarray(self.model.predict(frames), dtype=float))
            r_mm, theta_deg = mean[self._columns]
            return EdgeEstimate(r_mm * MM, math.radians(theta_deg), z=self._depth(mean))
        members = self.model.predict_members(frames)
        mean = self._mean(self.model.combine(members))
        r_mm, theta_deg = mean[self._columns]
        per_member = np.array([self._mean(m) for m in members])[:, self._columns]
        theta_gap = np.angle(np.exp(1j * np.radians(per_member[:, 1] - theta_deg)))
        return EdgeEstimate(r_mm * MM, math.radians(theta_deg), float(per_member[:, 0].std() * MM),
                            float(np.sqrt(np.mean(theta_gap ** 2))), z=self._depth(mean))

    def _depth(self, mean: np.ndarray) -> float:
        """The contact depth (m) from a contact's mean prediction, NaN for a model without a ``z`` target."""
        return math.nan if self._z_column is None else float(mean[self._z_column]) * MM
