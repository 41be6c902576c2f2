"""The paper's two edge-pose CNNs (Fig. 3) and a deeper one for real sensors: conv + max-pool stages,
dropout, a small dense net, and one output per target of the model's task (two for a wrapping angle).

``CnnA`` is the tapping network; ``CnnB`` puts conv stages without pooling in front and is trained
with random shifts; ``CnnDeep`` is wider and deeper with batch norm, for several targets on real
images. All carry their task and target normalisation, so a checkpoint predicts real units. With
``head: gaussian`` a network also outputs a variance per target and is trained by Gaussian negative
log-likelihood (``touchlab.model.gaussian``): ``predict`` gives its means, ``predict_with_std`` their σ too.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from touchlab.device import autocast
from touchlab.errors import TouchlabError
from touchlab.model.base import EdgePoseModel, Fitter
from touchlab.model.batch_stats import batch_norm_layers, reestimate_batch_norm, statistics_change
from touchlab.model.gaussian import HEADS, gaussian_nll, variance
from touchlab.model.reading_correction import STATE_KEYS as CORRECTION_KEYS
from touchlab.model.reading_correction import ReadingCorrection
from touchlab.task import Task, task_of


class TorchEdgePoseModel(nn.Module, EdgePoseModel):
    """A torch network mapping ``[N, C, H, W]`` floats in 0..1 to its task's encoded targets, plus ``predict``.

    ``in_channels`` (C) is the images' colour channels: 1 (grey, the default, so models saved before
    it existed load) or e.g. 3 for an RGB sensor; the trainer sets it from the dataset.

    Each target is one output, normalised by the training set's mean and standard deviation, except
    an angle that wraps, which is two outputs (sin, cos) decoded with atan2. ``head`` is ``mse`` (the
    paper's point estimate) or ``gaussian``: then the network outputs one log-variance per target after
    those ``n_outputs`` (``n_network_outputs`` in all), trained by Gaussian negative log-likelihood.
    """

    #: Random-shift augmentation the trainer applies by default (fraction of the image size).
    default_shift_fraction: float = 0.0
    #: The precision ``predict`` runs the network in (``touchlab.device.PRECISIONS``; set by ``place_model``).
    inference_precision: str = "32"
    resumable = True
    reads_colour = True

    def __init__(self, image_size: Sequence[int] = (128, 128), task: Mapping[str, Any] | Task | None = None,
                 in_channels: int = 1, head: str = "mse") -> None:
        super().__init__()
        self.image_size = tuple(int(s) for s in image_size)
        self.in_channels = int(in_channels)
        if self.in_channels < 1 or self.in_channels != in_channels:
            raise TouchlabError(f"model key in_channels={in_channels!r} must be a whole number ≥ 1")
        self._task = None if task is None else task_of(task)
        n = len(self.task.targets)
        if head not in HEADS:
            raise TouchlabError(f"model key head={head!r} must be one of {', '.join(HEADS)} (gaussian: a mean "
                                "and a variance per target, trained by Gaussian negative log-likelihood)")
        self.head_type = head
        self.n_outputs = sum(t.outputs for t in self.task.targets)
        self.n_network_outputs = self.n_outputs + (n if head == "gaussian" else 0)
        self.register_buffer("target_mean", torch.zeros(n))
        self.register_buffer("target_std", torch.ones(n))
        self.reading_correction: ReadingCorrection | None = None

    @property
    def has_std(self) -> bool:
        """A Gaussian head predicts each target's standard deviation."""
        return self.head_type == "gaussian"

    def fit_with(self, fitter: Fitter) -> tuple[EdgePoseModel, dict[str, float]]:
        """Trained as a network with Lightning (``touchlab.training``)."""
        return fitter.fit_network(self)

    def start_from(self, source: EdgePoseModel) -> None:
        """Take ``source``'s weights and output scaling: it must predict the same targets with the same layers."""
        if source.task.keys != self.task.keys:
            raise TouchlabError(f"it predicts {source.task.describe()}, but this training is for "
                                f"{self.task.describe()}; pass the matching task= or another model")
        theirs = {k: v for k, v in source.state_dict().items() if k not in CORRECTION_KEYS}  # training moves the readings
        mine = self.state_dict()
        differ = sorted(k for k in set(theirs) | set(mine)
                        if k not in theirs or k not in mine or tuple(theirs[k].shape) != tuple(mine[k].shape))
        if differ:
            raise TouchlabError(f"it is a different architecture ({source._label()}: weights {', '.join(differ[:4])} "
                                f"differ from {self._label()}'s); pass the same model= and model.* overrides it "
                                "was trained with")
        self.load_state_dict(theirs)

    def place(self, device: torch.device, precision: str) -> None:
        """Move the network to ``device``; ``predict`` runs it there under ``precision``'s autocast."""
        self.to(device)
        self.inference_precision = precision

    def restore(self, state: Mapping[str, Any]) -> None:
        """Load the saved weights (and reading correction, if it keeps one) and switch to eval mode (dropout
        off, batch norm's running statistics)."""
        self.correct_readings(ReadingCorrection.from_state(state))
        self.load_state_dict(state)
        self.eval()

    def correct_readings(self, correction: ReadingCorrection | None) -> None:
        """Map the means it predicts through ``correction`` from now on (None: none), kept as buffers so its
        model file holds it. A wrapping angle's target is refused: its reading is not a polynomial's."""
        if correction is not None:
            wrapping = [t.name for t in self.task.targets if t.wrap]
            if wrapping:
                raise TouchlabError(f"model {self._label()} reads the wrapping angle {', '.join(wrapping)}, which a "
                                    "polynomial reading correction cannot map; correct a model of a task without one")
            if correction.coefficients.shape[1] != len(self.task.targets):
                raise TouchlabError(f"the reading correction maps {correction.coefficients.shape[1]} targets, the "
                                    f"model reads {len(self.task.targets)} ({self.task.describe()})")
        for key, value in (correction.state() if correction is not None else dict.fromkeys(CORRECTION_KEYS)).items():
            if value is None:
                if hasattr(self, key):
                    delattr(self, key)
            else:
                self.register_buffer(key, torch.as_tensor(np.asarray(value)))
        self.reading_correction = correction

    def set_target_normalisation(self, mean: Sequence[float], std: Sequence[float]) -> None:
        """Store each target's mean and standard deviation (task units) the network's outputs are scaled by."""
        std_t = torch.as_tensor(std, dtype=torch.float32)
        if torch.any(std_t <= 0):
            raise TouchlabError(f"target standard deviations must be positive, got {std_t.tolist()}")
        self.target_mean.copy_(torch.as_tensor(mean, dtype=torch.float32))
        self.target_std.copy_(std_t)

    def normalise(self, targets: torch.Tensor) -> torch.Tensor:
        """Targets ``[N, targets]`` in task units → the network's outputs ``[N, n_outputs]``."""
        scaled = (targets - self.target_mean) / self.target_std
        if self.n_outputs == len(self.task.targets):
            return scaled
        columns = []
        for k, target in enumerate(self.task.targets):
            if target.wrap:
                angle = torch.deg2rad(targets[:, k])
                columns += [torch.sin(angle), torch.cos(angle)]
            else:
                columns.append(scaled[:, k])
        return torch.stack(columns, 1)

    def denormalise(self, outputs: torch.Tensor) -> torch.Tensor:
        """The network's outputs ``[N, n_network_outputs]`` → targets ``[N, targets]`` in task units (a Gaussian
        head's means)."""
        outputs = outputs[:, :self.n_outputs]
        if self.n_outputs == len(self.task.targets):
            return outputs * self.target_std + self.target_mean
        columns, i = [], 0
        for k, target in enumerate(self.task.targets):
            if target.wrap:
                columns.append(torch.rad2deg(torch.atan2(outputs[:, i], outputs[:, i + 1])))
                i += 2
            else:
                columns.append(outputs[:, i] * self.target_std[k] + self.target_mean[k])
                i += 1
        return torch.stack(columns, 1)

    def std(self, outputs: torch.Tensor) -> torch.Tensor:
        """A Gaussian head's outputs ``[N, n_network_outputs]`` → each target's standard deviation ``[N, targets]``
        in task units (a wrapping angle's from its chord, ≈ radians, in degrees)."""
        wraps = torch.tensor([t.wrap for t in self.task.targets], device=outputs.device)
        scale = torch.where(wraps, math.degrees(1.0), self.target_std)
        return variance(outputs[:, self.n_outputs:]).sqrt() * scale

    def loss(self, outputs: torch.Tensor, targets: torch.Tensor) -> torch.Tensor:
        """Mean squared error of the encoded targets, each target weighing the same; for a Gaussian head,
        their Gaussian negative log-likelihood under its predicted variances.

        A wrapping angle's (sin, cos) pair counts as one target (the squared chord between the two
        angles); without one this is exactly the MSE over all outputs.
        """
        if self.has_std:
            return gaussian_nll(self.task, outputs[:, :self.n_outputs], outputs[:, self.n_outputs:],
                                self.normalise(targets))
        return F.mse_loss(outputs, self.normalise(targets)) * (self.n_outputs / len(self.task.targets))

    def predict(self, images: np.ndarray) -> np.ndarray:
        """The task's targets ``[N, targets]`` (edge_2d: r_mm, theta_deg) for uint8 images ``[N, H, W]``
        (grey) or ``[N, H, W, C]`` (C = ``in_channels``), or one such image without the N axis; on the
        device the network is on, in its ``inference_precision`` (:func:`touchlab.device.place_model`)."""
        return self._decoded(images)[0]

    def predict_with_std(self, images: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A Gaussian head's means (as :meth:`predict`) and standard deviations, both ``[N, targets]`` in task units."""
        if not self.has_std:
            return super().predict_with_std(images)
        return self._decoded(images, with_std=True)

    def _decoded(self, images: np.ndarray, with_std: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
        """The network run on uint8 ``images``: the means in task units, and their σ when ``with_std``."""
        images = self._checked(images)
        was_training = self.training
        if was_training:
            self.eval()
        try:
            device = self.target_mean.device
            with torch.inference_mode():
                x = self._network_input(images)
                with autocast(device, self.inference_precision):
                    outputs = self(x).float()
                mean = self.denormalise(outputs).cpu().numpy().astype(np.float64)
                if self.reading_correction is not None:
                    mean = self.reading_correction(mean)
                return mean, self.std(outputs).cpu().numpy().astype(np.float64) if with_std else None
        finally:
            if was_training:
                self.train()


    def adapt_statistics(self, images: np.ndarray, batch_size: int = 256) -> list[dict[str, float]]:
        """Re-estimate every batch-norm layer's running mean and variance on ``images`` (uint8, as
        :meth:`predict` takes them; no label is read, no weight trained: AdaBN,
        :mod:`touchlab.model.batch_stats`). Returns how far each layer's statistics moved
        (:func:`~touchlab.model.batch_stats.statistics_change`). A network without batch norm is refused."""
        images = self._checked(images)
        if not batch_norm_layers(self):
            raise TouchlabError(f"model {self._label()} has no batch-norm layer, so no batch statistics to "
                                "re-estimate; adapt a network trained with batch norm (e.g. model=cnn_real)")
        if len(images) == 0:
            raise TouchlabError(f"{self._label()}: no images to re-estimate the batch statistics on")
        batches = (self._network_input(images[i:i + batch_size]) for i in range(0, len(images), batch_size))
        before = reestimate_batch_norm(self, batches)
        return [statistics_change(layer, old) for layer, old in zip(batch_norm_layers(self), before)]

    def _checked(self, images: np.ndarray) -> np.ndarray:
        """``images`` as ``[N, H, W(, C)]`` uint8 of the network's frame shape, or a TouchlabError naming the fix."""
        images = np.asarray(images)
        frame = self.image_size if self.in_channels == 1 else (*self.image_size, self.in_channels)
        if images.ndim == len(frame):
            images = images[None]
        if images.dtype != np.uint8 or tuple(images.shape[1:]) != frame:
            raise TouchlabError(
                f"{type(self).__name__} expects uint8 images of shape {frame} (height, width"
                f"{', channels' if self.in_channels > 1 else ''}), got {images.dtype} {images.shape}; resize "
                "them, or train the model on images of this sensor (image_size and channels come from the data)"
            )
        return images

    def _network_input(self, images: np.ndarray) -> torch.Tensor:
        """Checked uint8 images as the network's ``[N, C, H, W]`` floats in 0..1 on its device."""
        x = torch.from_numpy(np.ascontiguousarray(images)).to(self.target_mean.device)
        x = x.unsqueeze(1) if self.in_channels == 1 else x.permute(0, 3, 1, 2)
        return x.to(torch.float32).mul_(1.0 / 255.0)


class _EdgeCnn(TorchEdgePoseModel):
    """Unpooled conv stages → conv + 2×2 max-pool stages → dropout → dense (ReLU) → the task's outputs."""

    def __init__(
        self,
        pre_channels: Sequence[int],
        conv_channels: Sequence[int],
        dense: Sequence[int] | int,
        kernel_size: int,
        dropout: float,
        batch_norm: bool,
        image_size: Sequence[int],
        name: str,
        task: Mapping[str, Any] | Task | None = None,
        in_channels: int = 1,
        head: str = "mse",
    ) -> None:
        super().__init__(image_size, task, in_channels, head)
        self.name = name
        if not conv_channels:
            raise TouchlabError(f"{name}: conv_channels must list at least one stage, got {list(conv_channels)}")
        layers: list[nn.Module] = []
        in_channels, size = self.in_channels, list(self.image_size)
        for channels in pre_channels:
            layers += _conv(in_channels, channels, kernel_size, batch_norm)
            in_channels = channels
        for channels in conv_channels:
            if min(size) < 2:
                raise TouchlabError(
                    f"{name}: {len(conv_channels)} pooling stages shrink a {self.image_size} image below "
                    "one pixel; use fewer conv_channels"
                )
            layers += self._pooled_stage(in_channels, channels, kernel_size, batch_norm)
            in_channels, size = channels, [s // 2 for s in size]
        # The 1-channel input convolves fastest in NCHW; after the first pool, channels-last is faster.
        first_pool = next(i for i, layer in enumerate(layers) if isinstance(layer, _MaxPool2))
        layers.insert(first_pool + 1, _ChannelsLast())
        self.features = nn.Sequential(*layers)
        widths = [in_channels * size[0] * size[1], *([dense] if isinstance(dense, int) else dense)]
        dense_net: list[nn.Module] = [nn.Flatten(), nn.Dropout(dropout)]
        for fan_in, fan_out in zip(widths[:-1], widths[1:]):
            dense_net += [nn.Linear(fan_in, fan_out), nn.ReLU(inplace=True)]
        dense_net.append(nn.Linear(widths[-1], self.n_network_outputs))
        self.head = nn.Sequential(*dense_net)
        glorot_init(self)

    @staticmethod
    def _pooled_stage(in_channels: int, out_channels: int, kernel_size: int, batch_norm: bool) -> list[nn.Module]:
        """One conv stage that halves the image: conv, ReLU (, batch norm), 2×2 max-pool."""
        stage = _conv(in_channels, out_channels, kernel_size, batch_norm)
        if batch_norm:
            stage.append(_MaxPool2())
        else:  # max-pool before ReLU: the same values (ReLU is monotone), ReLU on a quarter of them
            stage.insert(1, _MaxPool2())
        return stage

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """``[N, C, H, W]`` in 0..1 → encoded targets ``[N, n_outputs]``."""
        return self.head(self.features(x))


class CnnA(_EdgeCnn):
    """The tapping network (Fig. 3a): conv (ReLU) + max-pool stages, dropout 0.25, dense net."""

    def __init__(
        self,
        conv_channels: Sequence[int] = (8, 16, 16, 16, 16),
        dense: Sequence[int] | int = 32,
        kernel_size: int = 3,
        dropout: float = 0.25,
        batch_norm: bool = False,
        image_size: Sequence[int] = (128, 128),
        name: str = "cnn_a",
        task: Mapping[str, Any] | Task | None = None,
        in_channels: int = 1,
        head: str = "mse",
    ) -> None:
        super().__init__((), conv_channels, dense, kernel_size, dropout, batch_norm, image_size, name, task,
                         in_channels, head)


class CnnB(_EdgeCnn):
    """The sliding network (Fig. 3b): unpooled conv stages in front of ``CnnA``; trained with 0–2 % shifts."""

    default_shift_fraction = 0.02

    def __init__(
        self,
        pre_channels: Sequence[int] = (8,),
        conv_channels: Sequence[int] = (8, 16, 16, 16, 16),
        dense: Sequence[int] | int = 32,
        kernel_size: int = 3,
        dropout: float = 0.25,
        batch_norm: bool = False,
        image_size: Sequence[int] = (128, 128),
        name: str = "cnn_b",
        task: Mapping[str, Any] | Task | None = None,
        in_channels: int = 1,
        head: str = "mse",
    ) -> None:
        if not pre_channels:
            raise TouchlabError(f"{name}: pre_channels must list at least one unpooled conv stage")
        super().__init__(pre_channels, conv_channels, dense, kernel_size, dropout, batch_norm, image_size, name,
                         task, in_channels, head)


class CnnDeep(_EdgeCnn):
    """A deeper, wider net for several targets on real images: conv + max-pool + batch norm stages
    (32-64-128-128-256 channels), dropout, a two-layer dense net; about five times cnn_a's training
    time per batch on a CPU."""

    def __init__(
        self,
        conv_channels: Sequence[int] = (32, 64, 128, 128, 256),
        dense: Sequence[int] | int = (256, 64),
        kernel_size: int = 3,
        dropout: float = 0.25,
        batch_norm: bool = True,
        image_size: Sequence[int] = (128, 128),
        name: str = "cnn_deep",
        task: Mapping[str, Any] | Task | None = None,
        in_channels: int = 1,
        head: str = "mse",
    ) -> None:
        super().__init__((), conv_channels, dense, kernel_size, dropout, batch_norm, image_size, name, task,
                         in_channels, head)

    @staticmethod
    def _pooled_stage(in_channels: int, out_channels: int, kernel_size: int, batch_norm: bool) -> list[nn.Module]:
        """Conv, 2×2 max-pool, batch norm, ReLU: batch norm and ReLU on a quarter of the values the usual
        conv-BN-ReLU-pool order gives them (the same function wherever a channel's batch-norm scale is positive)."""
        layers: list[nn.Module] = [nn.Conv2d(in_channels, out_channels, kernel_size, padding=kernel_size // 2),
                                   _MaxPool2()]
        if batch_norm:
            layers.append(nn.BatchNorm2d(out_channels))
        return [*layers, nn.ReLU(inplace=True)]


class _MaxPool2(nn.MaxPool2d):
    """2×2 max-pool; without autograd an NCHW input takes a strided-maximum path ~6x faster on CPU."""

    def __init__(self) -> None:
        super().__init__(2)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if torch.is_grad_enabled() or not x.is_contiguous():
            return super().forward(x)
        h, w = x.shape[-2] // 2 * 2, x.shape[-1] // 2 * 2
        return torch.maximum(
            torch.maximum(x[..., 0:h:2, 0:w:2], x[..., 0:h:2, 1:w:2]),
            torch.maximum(x[..., 1:h:2, 0:w:2], x[..., 1:h:2, 1:w:2]),
        )


class _ChannelsLast(nn.Module):
    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x.contiguous(memory_format=torch.channels_last)


def _conv(in_channels: int, out_channels: int, kernel_size: int, batch_norm: bool) -> list[nn.Module]:
    layers: list[nn.Module] = [nn.Conv2d(in_channels, out_channels, kernel_size, padding=kernel_size // 2)]
    layers.append(nn.ReLU(inplace=True))
    if batch_norm:
        layers.append(nn.BatchNorm2d(out_channels))
    return layers


def glorot_init(module: nn.Module) -> None:
    """Keras defaults: Glorot-uniform weights and zero biases for every conv and dense layer."""
    for layer in module.modules():
        if isinstance(layer, nn.Conv2d | nn.Linear):
            nn.init.xavier_uniform_(layer.weight)
            nn.init.zeros_(layer.bias)
