"""Training any edge-pose torch model with Lightning: loss, metrics, the paper's optimiser and callbacks.

MSE on the model's encoded targets, each target weighing the same (for edge_2d: MSE on normalised
(r, θ), the paper's loss), or a Gaussian head's negative log-likelihood (``model.head=gaussian``, its mean
predicted σ logged as ``val_std_<key>``); validation MAE per target in its units; Adam with ``lr_schedule``
``keras_decay`` (the paper's: lr / (1 + decay·step), stepped every batch), ``onecycle`` (the fast recipe's) or ``cosine``, the last
two over all of ``max_epochs`` (conf/recipe holds the recipes); random
integer shifts (0–2 % of the image) as augmentation; early stopping on ``val_loss``; optionally an
exponential moving average of the weights (Lightning's ``EMAWeightAveraging``), validated and kept.
"""
from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pytorch_lightning as pl
import torch
import torch.nn.functional as F
from pytorch_lightning.callbacks import EarlyStopping, EMAWeightAveraging, ModelCheckpoint
from pytorch_lightning.plugins.io import TorchCheckpointIO
from omegaconf import DictConfig, OmegaConf
from torch.utils.data import DataLoader

from touchlab.errors import TouchlabError
from touchlab.files import temporary_sibling
from touchlab.model.cnn import TorchEdgePoseModel
from touchlab.model.model_file import NotPlainFile, load_plain
from touchlab.model.store import model_option, rebuild
from touchlab.torch_dataset import FrameDataset


def keras_decay(decay: float):
    """The factor Keras applies to the learning rate after ``step`` updates: ``1 / (1 + decay·step)``."""
    return lambda step: 1.0 / (1.0 + decay * step)


LR_SCHEDULES = ("keras_decay", "onecycle", "cosine")


def subset_taps(taps: np.ndarray, fraction: float, seed: int = 0) -> np.ndarray:
    """A seeded random ``fraction`` of ``taps`` (at least one tap, sorted): training on part of a dataset."""
    if not 0.0 < fraction <= 1.0:
        raise TouchlabError(f"train_fraction must be in (0, 1], got {fraction}")
    if fraction == 1.0:
        return np.asarray(taps)
    n = max(1, int(round(fraction * len(taps))))
    return np.sort(np.random.default_rng(seed).choice(np.asarray(taps), n, replace=False))


def random_shift(images: torch.Tensor, max_shift: int, generator: torch.Generator | None = None) -> torch.Tensor:
    """Shift each image of ``[N, C, H, W]`` by its own random integer (dy, dx) in ±max_shift, edge-padded."""
    if max_shift <= 0:
        return images
    n, _, h, w = images.shape
    padded = F.pad(images, (max_shift,) * 4, mode="replicate")
    dy, dx = torch.randint(-max_shift, max_shift + 1, (2, n), generator=generator, device=images.device)
    rows = (torch.arange(h, device=images.device) + max_shift)[None, :] + dy[:, None]
    cols = (torch.arange(w, device=images.device) + max_shift)[None, :] + dx[:, None]
    batch = torch.arange(n, device=images.device)[:, None, None]
    return padded.permute(0, 2, 3, 1)[batch, rows[:, :, None], cols[:, None, :]].permute(0, 3, 1, 2)


class EdgePoseRegressor(pl.LightningModule):
    """Lightning wrapper for any ``TorchEdgePoseModel``: normalised-MSE loss, MAE per target in its units."""

    def __init__(
        self,
        model: TorchEdgePoseModel,
        lr: float = 1e-4,
        decay: float = 1e-6,
        shift_fraction: float | None = None,
        model_config: Mapping[str, Any] | None = None,
        lr_schedule: str = "keras_decay",
    ) -> None:
        """``model_config`` (the model's ``_target_`` config) is saved with checkpoints for :func:`load_checkpoint`;
        ``lr_schedule`` is one of ``LR_SCHEDULES`` (``decay`` applies to ``keras_decay`` only)."""
        super().__init__()
        if lr_schedule not in LR_SCHEDULES:
            raise TouchlabError(f"lr_schedule={lr_schedule!r} is not one of {', '.join(LR_SCHEDULES)}")
        self.lr_schedule = lr_schedule
        if not isinstance(model, TorchEdgePoseModel):
            raise TouchlabError(f"EdgePoseRegressor trains torch models; {type(model).__name__} is not one (fit it directly)")
        self.model = model
        self.lr, self.decay = float(lr), float(decay)
        fraction = model.default_shift_fraction if shift_fraction is None else float(shift_fraction)
        self.max_shift = int(round(fraction * min(model.image_size)))
        if isinstance(model_config, DictConfig):
            model_config = OmegaConf.to_container(model_config, resolve=True)
        self.save_hyperparameters(ignore=["model"])

    def fit_normalisation(self, targets: torch.Tensor | np.ndarray) -> None:
        """Scale the model's outputs by the training targets' mean and standard deviation, per target
        (a wrapping angle, read as sin and cos, is not scaled)."""
        targets = torch.as_tensor(targets, dtype=torch.float32)
        n = len(self.model.task.targets)
        if targets.ndim != 2 or targets.shape[1] != n:
            raise TouchlabError(f"the training targets are {tuple(targets.shape)}, but the model predicts {n} "
                                f"targets of {self.model.task.describe()}")
        std = targets.std(0) if len(targets) > 1 else torch.ones(n)
        mean, std = targets.mean(0), torch.where(std > 0, std, torch.ones_like(std))
        wraps = torch.tensor([t.wrap for t in self.model.task.targets])
        self.model.set_target_normalisation(torch.where(wraps, 0.0, mean), torch.where(wraps, 1.0, std))

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        """Normalised outputs for ``[N, C, H, W]`` images in 0..1."""
        return self.model(images)

    def training_step(self, batch: tuple[torch.Tensor, torch.Tensor], batch_idx: int) -> torch.Tensor:
        images, targets = batch
        loss = self.model.loss(self.model(random_shift(images, self.max_shift)), targets)
        self.log("train_loss", loss, on_step=False, on_epoch=True, batch_size=len(images))
        return loss

    def validation_step(self, batch: tuple[torch.Tensor, torch.Tensor], batch_idx: int) -> None:
        images, targets = batch
        outputs = self.model(images)
        task = self.model.task
        error = task.error(self.model.denormalise(outputs), targets).abs().mean(0)
        n = len(images)
        self.log("val_loss", self.model.loss(outputs, targets), on_epoch=True, prog_bar=True, batch_size=n)
        for k, key in enumerate(task.keys):
            self.log(f"val_mae_{key}", error[k], on_epoch=True, batch_size=n)
        if self.model.has_std:  # a Gaussian head: the σ it predicts, beside the error it makes
            std = self.model.std(outputs).mean(0)
            for k, key in enumerate(task.keys):
                self.log(f"val_std_{key}", std[k], on_epoch=True, batch_size=n)

    def configure_optimizers(self) -> dict[str, Any]:
        optimizer = torch.optim.Adam(self.model.parameters(), lr=self.lr)
        if self.lr_schedule == "keras_decay":
            schedule = torch.optim.lr_scheduler.LambdaLR(optimizer, keras_decay(self.decay))
        elif self.lr_schedule == "onecycle":  # warm up to lr over 30 % of all steps, then anneal to ~0
            schedule = torch.optim.lr_scheduler.OneCycleLR(optimizer, max_lr=self.lr,
                                                           total_steps=self._total_steps())
        else:
            schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimizer, T_max=self._total_steps())
        return {"optimizer": optimizer, "lr_scheduler": {"scheduler": schedule, "interval": "step", "frequency": 1}}


    def _total_steps(self) -> int:
        """Optimiser steps over all of ``max_epochs`` (early stopping may end sooner)."""
        return max(1, int(self.trainer.estimated_stepping_batches))


def split_taps(n_taps: int, val_fraction: float = 0.2, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Random train/validation tap indices (sorted); every frame of a tap then falls on one side."""
    if n_taps < 2 or not 0.0 < val_fraction < 1.0:
        raise TouchlabError(f"split_taps needs ≥ 2 taps and 0 < val_fraction < 1, got {n_taps} taps, {val_fraction}")
    order = np.random.default_rng(seed).permutation(n_taps)
    n_val = min(max(1, int(round(val_fraction * n_taps))), n_taps - 1)
    return np.sort(order[n_val:]), np.sort(order[:n_val])


def make_loader(frames: FrameDataset, batch_size: int = 32, shuffle: bool = False, seed: int = 0) -> DataLoader:
    """An in-process DataLoader over in-memory frames (no workers: the data are already tensors)."""
    generator = torch.Generator().manual_seed(seed) if shuffle else None
    return DataLoader(frames, batch_size=batch_size, shuffle=shuffle, num_workers=0, generator=generator)


class AtomicCheckpointIO(TorchCheckpointIO):
    """Checkpoints written to a temp file and renamed into place: a training killed mid-save keeps
    its previous ``last.ckpt`` intact instead of a truncated one, so ``resume=true`` can load it."""

    def save_checkpoint(self, checkpoint: dict[str, Any], path: str | Path, storage_options: Any = None) -> None:
        tmp = temporary_sibling(Path(path))
        super().save_checkpoint(checkpoint, tmp, storage_options)
        os.replace(tmp, path)


def make_trainer(
    max_epochs: int,
    patience: int = 5,
    logger: Any = False,
    checkpoint_dir: str | Path | None = None,
    accelerator: str = "auto",
    ema_decay: float | None = None,
    deterministic: bool = False,
    precision: str = "32-true",
    **kwargs: Any,
) -> pl.Trainer:
    """A Trainer with early stopping and best/last checkpoints on ``val_loss``, written atomically.

    With ``ema_decay`` the weights validated, checkpointed and kept are an exponential moving average
    of the trained ones, updated every step. ``deterministic`` makes torch use only deterministic
    algorithms (Lightning's ``deterministic=True``). ``precision`` is one of ``touchlab.device.PRECISIONS``:
    with ``bf16-mixed`` the convolutions run in bfloat16 under autocast (about 2× the steps/s on a CPU
    with AMX), the weights stay float32.
    """
    from touchlab.device import trainer_precision

    precision = trainer_precision(precision)
    callbacks = [
        EarlyStopping(monitor="val_loss", patience=patience, mode="min"),
        ModelCheckpoint(dirpath=checkpoint_dir, monitor="val_loss", mode="min", save_last=True, save_top_k=1),
    ]
    if ema_decay is not None:
        callbacks.insert(0, EMAWeightAveraging(decay=float(ema_decay)))
    options: dict[str, Any] = dict(
        max_epochs=max_epochs, accelerator=accelerator, devices=1, logger=logger, callbacks=callbacks,
        enable_progress_bar=False, enable_model_summary=False, log_every_n_steps=10,
        plugins=[AtomicCheckpointIO()], deterministic=bool(deterministic), precision=precision,
    )
    options.update(kwargs)
    return pl.Trainer(**options)


def load_checkpoint(checkpoint: str | Path) -> TorchEdgePoseModel:
    """The trained model of a Lightning checkpoint written by ``make_trainer``, in eval mode, predicting real units.

    Read with ``weights_only=True``; the model is rebuilt from the ``model_config`` it recorded the way a
    model file's is (:func:`touchlab.model.store.rebuild`), so a checkpoint cannot run code either."""
    path = Path(checkpoint)
    if not path.is_file():
        raise TouchlabError(f"model checkpoint {path} does not exist; train one with `touchlab train` or fix the path")
    try:
        state = load_plain(path)
        config = state["hyper_parameters"]["model_config"]
        weights = {k.removeprefix("model."): v for k, v in state["state_dict"].items() if k.startswith("model.")}
    except NotPlainFile as exc:
        raise TouchlabError(f"model checkpoint {path} {exc.reason}; give a .ckpt that `touchlab train` wrote") from None
    except (KeyError, TypeError, AttributeError) as exc:
        raise TouchlabError(f"{path} is not an EdgePoseRegressor checkpoint (missing {exc})") from None
    if not config:
        raise TouchlabError(f"{path} was saved without model_config; pass model_config to EdgePoseRegressor when training")
    try:
        option = model_option(config)
    except TouchlabError as exc:
        raise TouchlabError(f"model checkpoint {path} is refused: {exc}") from None
    return rebuild(option, weights, f"model checkpoint {path}")
