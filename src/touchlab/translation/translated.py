"""A pose model that reads translated images: each batch goes through a translator, then the model.

``evaluate`` and the ``model`` perception wrap their model in :class:`TranslatedModel` (``translator_path=``),
so both translate through this one class, batched, on the model's device.
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from touchlab.model.base import EdgePoseModel
from touchlab.model.ensemble import combine_members
from touchlab.translation.base import ImageTranslator
from touchlab.translation.store import load_translator

if TYPE_CHECKING:
    import torch


class TranslatedModel(EdgePoseModel):
    """``model``'s predictions on ``translator``'s images of the frames it is given. Its members are the
    model's (an ensemble's predictions are combined as the ensemble does), each reading the translated frames."""

    def __init__(self, model: EdgePoseModel, translator: ImageTranslator) -> None:
        self.model, self.translator = model, translator
        self._task = model.task

    @property
    def members(self) -> list[EdgePoseModel]:
        """The pose model's members (one unless it is an ensemble)."""
        return self.model.members

    def predict(self, images: np.ndarray) -> np.ndarray:
        return self.model.predict(self.translator.translate(images))

    def predict_members(self, images: np.ndarray) -> np.ndarray:
        return self.model.predict_members(self.translator.translate(images))

    @property
    def has_std(self) -> bool:
        """Whether the pose model predicts each target's σ (a Gaussian head)."""
        return self.model.has_std

    def predict_with_std(self, images: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self.model.predict_with_std(self.translator.translate(images))

    def combine(self, member_predictions: np.ndarray) -> np.ndarray:
        """The combined prediction from the members' ``[members, N, targets]``: their mean."""
        return combine_members(member_predictions, self.task)

    def place(self, device: torch.device, precision: str) -> None:
        """The model and the translator both work on ``device`` in ``precision``."""
        self.model.place(device, precision)
        self.translator.place(device, precision)


def with_translator(model: EdgePoseModel, location: str | Path | None) -> EdgePoseModel:
    """``model`` reading the images the translator at ``location`` makes; ``model`` itself when ``location`` is None."""
    if not location:
        return model
    return TranslatedModel(model, load_translator(location))
