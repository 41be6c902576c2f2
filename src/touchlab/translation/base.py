"""The translator plugin interface: a torch network mapping grey tactile images to images of the same size.

A translator learns to turn a real sensor's image into the simulated image at the same pose
(``touchlab translate``), so a pose model trained in simulation reads real contacts. ``translate`` is what
``evaluate`` and the ``model`` perception call: uint8 images in, uint8 images out, batched on the
translator's device.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import torch
from torch import nn

from touchlab.device import autocast
from touchlab.errors import TouchlabError


class ImageTranslator(nn.Module):
    """Grey images ``[N, 1, H, W]`` in 0..1 to images of the same shape on the same scale (``forward``; values
    outside 0..1 are allowed and clipped by :meth:`translate`), and :meth:`translate` for uint8 frames.
    ``image_size`` is the (H, W) it was trained on (None: any size :meth:`check_size` accepts); ``translate``
    refuses another size."""

    #: The precision ``translate`` runs the network in (``touchlab.device.PRECISIONS``; set by :meth:`place`).
    inference_precision: str = "32"

    def __init__(self, image_size: Sequence[int] | None = None, name: str = "translator") -> None:
        super().__init__()
        self.name = name
        self.image_size = None if image_size is None else tuple(int(s) for s in image_size)
        if self.image_size is not None:
            if len(self.image_size) != 2:
                raise TouchlabError(f"translator key image_size={list(image_size)} must be [height, width]")
            self.check_size(*self.image_size)

    def check_size(self, height: int, width: int) -> None:
        """Refuse an image size the network cannot map (the base accepts any)."""

    def place(self, device: torch.device, precision: str) -> None:
        """Translate on ``device`` under ``precision``'s autocast."""
        self.to(device)
        self.inference_precision = precision

    def restore(self, state: Mapping[str, Any]) -> None:
        """Load saved weights and switch to eval mode."""
        self.load_state_dict(state)
        self.eval()

    @property
    def device(self) -> torch.device:
        """Where the network's weights are (the CPU for one without weights)."""
        return next((p.device for p in self.parameters()), torch.device("cpu"))

    def translate(self, images: np.ndarray) -> np.ndarray:
        """Translated uint8 images ``[N, H, W]`` of uint8 grey ``images [N, H, W]``, in one batch on the
        translator's device."""
        images = np.asarray(images)
        if images.dtype != np.uint8 or images.ndim != 3:
            raise TouchlabError(f"translator {self.name} translates uint8 grey images [N, height, width], got "
                                f"{images.dtype} {images.shape}")
        if self.image_size is not None and tuple(images.shape[1:]) != self.image_size:
            raise TouchlabError(f"translator {self.name} was trained on {self.image_size[0]}x{self.image_size[1]} "
                                f"images, got {images.shape[1]}x{images.shape[2]}; train one on this sensor's images")
        was_training = self.training
        self.eval()
        try:
            device = self.device
            with torch.inference_mode():
                x = torch.from_numpy(np.ascontiguousarray(images)).to(device).unsqueeze(1)
                x = x.to(torch.float32).mul_(1.0 / 255.0)
                with autocast(device, self.inference_precision):
                    y = self(x)
                return to_uint8(y.float())[:, 0].cpu().numpy()
        finally:
            self.train(was_training)


def to_uint8(images: torch.Tensor) -> torch.Tensor:
    """Images in 0..1 (clipped) as uint8 grey levels, rounded."""
    return images.clamp(0.0, 1.0).mul(255.0).round_().to(torch.uint8)
