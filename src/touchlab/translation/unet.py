"""A small U-Net translator: conv stages that halve the image ``depth`` times, then grow it back, each
upward stage joined to the downward stage of its size (skip connections), a linear 1x1 output
(a sigmoid there saturates at the dark background early in training and never recovers the pins).

The default (8 base channels, depth 3) trains on 200 pairs of 128x128 images for 30 epochs on two CPU
cores in minutes; the skips carry the pins' positions, the deep stages the context that says how a real
pin's blob becomes a simulated one.
"""
from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn

from touchlab.errors import TouchlabError
from touchlab.translation.base import ImageTranslator

MAX_DEPTH = 6


def _stage(in_channels: int, out_channels: int, batch_norm: bool) -> nn.Sequential:
    """Two 3x3 convolutions, each with batch norm (if ``batch_norm``) and ReLU, the image size kept."""
    layers: list[nn.Module] = []
    for fan_in in (in_channels, out_channels):
        layers.append(nn.Conv2d(fan_in, out_channels, 3, padding=1))
        layers += [nn.BatchNorm2d(out_channels)] if batch_norm else []
        layers.append(nn.ReLU(inplace=True))
    return nn.Sequential(*layers)


class UNet(ImageTranslator):
    """U-Net with ``base_channels`` channels at full size, doubled at each of ``depth`` halvings; ``batch_norm``
    after every convolution (without it, training on sparse pin images sometimes collapses to the dark
    background: 1 of 5 seeds on the test pairs)."""

    def __init__(self, base_channels: int = 8, depth: int = 3, batch_norm: bool = True,
                 image_size: Sequence[int] | None = None, name: str = "unet") -> None:
        if not isinstance(base_channels, int) or isinstance(base_channels, bool) or base_channels < 1:
            raise TouchlabError(f"translator key base_channels={base_channels!r} must be a whole number >= 1 (e.g. 8)")
        if not isinstance(depth, int) or isinstance(depth, bool) or not 1 <= depth <= MAX_DEPTH:
            raise TouchlabError(f"translator key depth={depth!r} must be a whole number in 1..{MAX_DEPTH} (e.g. 3)")
        self.base_channels, self.depth = base_channels, depth
        super().__init__(image_size, name)
        widths = [base_channels * 2 ** k for k in range(depth + 1)]
        norm = bool(batch_norm)
        self.down = nn.ModuleList([_stage(1, widths[0], norm)]
                                  + [_stage(a, b, norm) for a, b in zip(widths, widths[1:])])
        self.pool = nn.MaxPool2d(2)
        self.up = nn.ModuleList([nn.ConvTranspose2d(b, a, 2, stride=2) for a, b in zip(widths, widths[1:])])
        self.merge = nn.ModuleList([_stage(2 * a, a, norm) for a in widths[:-1]])
        self.out = nn.Conv2d(widths[0], 1, 1)

    def check_size(self, height: int, width: int) -> None:
        """Both sides must halve ``depth`` times without a remainder."""
        step = 2 ** self.depth
        if height % step or width % step or min(height, width) < step:
            raise TouchlabError(f"translator {self.name} with depth={self.depth} needs image sides that are multiples "
                                f"of {step}, got {height}x{width}; use a smaller translator.depth")

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        self.check_size(*images.shape[-2:])
        skips, x = [], images
        for k, stage in enumerate(self.down):
            x = stage(self.pool(x) if k else x)
            skips.append(x)
        for k in reversed(range(self.depth)):
            x = self.merge[k](torch.cat([skips[k], self.up[k](x)], dim=1))
        return self.out(x)
