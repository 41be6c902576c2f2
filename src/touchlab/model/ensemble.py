"""Several trained models read as one: the mean of their predictions (a deep ensemble).

Models trained alike but from different seeds agree on the data they were trained on and disagree
where they extrapolate (another sensor, a new object); averaging them removes the part of the
error each one makes on its own, and their spread shows how far they extrapolate.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from touchlab.errors import TouchlabError
from touchlab.model.base import EdgePoseModel
from touchlab.task import Task, task_of, wrap_degrees

if TYPE_CHECKING:
    import torch


class EnsembleModel(EdgePoseModel):
    """The mean of its members' predictions (of one task's targets).

    A wrapping angle is averaged as a direction (the angle of the mean unit vector), so members at
    179° and −179° give 180°, not 0°.
    """

    def __init__(self, members: Sequence[EdgePoseModel]) -> None:
        if len(members) < 2:
            raise TouchlabError(f"an ensemble needs at least two models, got {len(members)}; "
                                "pass model_path=[A.pt,B.pt,...] or a single model_path=A.pt")
        self._members = list(members)
        tasks = [m.task for m in self._members]
        if any(not t.same_targets(tasks[0]) for t in tasks[1:]):
            raise TouchlabError("the models of an ensemble must predict the same targets; got "
                                + ", ".join(t.describe() for t in tasks))
        self._task = tasks[0]

    @property
    def members(self) -> list[EdgePoseModel]:
        """The models it averages."""
        return self._members

    def predict_members(self, images: np.ndarray) -> np.ndarray:
        """Each member's predictions, ``[members, N, targets]``."""
        return np.stack([np.asarray(m.predict(images), dtype=np.float64) for m in self.members])

    def predict(self, images: np.ndarray) -> np.ndarray:
        return self.combine(self.predict_members(images))

    def combine(self, member_predictions: np.ndarray) -> np.ndarray:
        """The ensemble's prediction from its members' ``[members, N, targets]``: their mean."""
        return combine_members(member_predictions, self.task)

    @property
    def has_std(self) -> bool:
        """Whether every member predicts its own σ (Gaussian heads): then the ensemble gives a mixture's σ."""
        return all(m.has_std for m in self.members)

    def predict_with_std(self, images: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The members' mixture: their mean prediction and √(mean σ² + the members' spread²) per target."""
        if not self.has_std:
            return super().predict_with_std(images)
        means, stds = zip(*(m.predict_with_std(images) for m in self.members))
        return mixture(np.stack(means), np.stack(stds), self.task)

    def adapt_statistics(self, images: np.ndarray, batch_size: int = 256) -> list[dict[str, float]]:
        """Every member's statistics re-estimated on ``images``; how far their layers' moved, member after member."""
        return [change for member in self.members for change in member.adapt_statistics(images, batch_size)]

    def place(self, device: torch.device, precision: str) -> None:
        """Every member predicts on ``device`` in ``precision``."""
        for member in self.members:
            member.place(device, precision)


def combine_members(member_predictions: np.ndarray, task: Task | None = None) -> np.ndarray:
    """The mean over members of ``[members, N, targets]``, a wrapping angle's as a direction (degrees)."""
    mean = member_predictions.mean(axis=0)
    for k, target in enumerate(task_of(task).targets):
        if target.wrap:
            angle = np.radians(member_predictions[..., k])
            mean[:, k] = np.degrees(np.arctan2(np.sin(angle).mean(0), np.cos(angle).mean(0)))
    return mean


def mixture(means: np.ndarray, stds: np.ndarray, task: Task | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The mean and standard deviation of an equal mixture of the Gaussians ``means, stds [K, N, targets]``
    (task units) over K (an ensemble's members, a contact's frames): the mean of the means (a wrapping
    angle's as a direction) and √(mean σ² + the means' spread about it), the law of total variance."""
    means, stds = np.asarray(means, dtype=np.float64), np.asarray(stds, dtype=np.float64)
    task = task_of(task)
    mean = combine_members(means, task)
    gap = means - mean[None]
    for k, target in enumerate(task.targets):
        if target.wrap:
            gap[..., k] = wrap_degrees(gap[..., k])
    return mean, np.sqrt((stds ** 2).mean(axis=0) + (gap ** 2).mean(axis=0))
