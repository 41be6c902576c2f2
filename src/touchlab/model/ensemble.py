"""Several trained models read as one: the mean of their predictions (a deep ensemble).

Models trained alike but from different seeds agree on the data they were trained on and disagree
where they extrapolate (another sensor, a new object); averaging them removes the part of the
error each one makes on its own, and their spread shows how far they extrapolate.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from touchlab.errors import TouchlabError
from touchlab.model.base import EdgePoseModel


class EnsembleModel(EdgePoseModel):
    """The mean (r_mm, theta_deg) of its members' predictions."""

    def __init__(self, members: Sequence[EdgePoseModel]) -> None:
        if len(members) < 2:
            raise TouchlabError(f"an ensemble needs at least two models, got {len(members)}; "
                                "pass model_path=[A.pt,B.pt,...] or a single model_path=A.pt")
        self.members = list(members)

    def predict_members(self, images: np.ndarray) -> np.ndarray:
        """Each member's predictions, ``[members, N, 2]``."""
        return np.stack([np.asarray(m.predict(images), dtype=np.float64) for m in self.members])

    def predict(self, images: np.ndarray) -> np.ndarray:
        return self.combine(self.predict_members(images))

    @staticmethod
    def combine(member_predictions: np.ndarray) -> np.ndarray:
        """The ensemble's prediction from its members' ``[members, N, 2]``: their mean."""
        return member_predictions.mean(axis=0)


def member_predictions(model: EdgePoseModel, images: np.ndarray) -> np.ndarray:
    """``[members, N, 2]`` predictions: an ensemble's members', or one model's as a single member."""
    if isinstance(model, EnsembleModel):
        return model.predict_members(images)
    return np.asarray(model.predict(images), dtype=np.float64)[None]
