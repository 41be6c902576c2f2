"""Training a translator with Lightning: L1 between the translated real image and the sim image of each
pair (plus, with ``gradient_weight``, L1 between their spatial gradients, which sharpens pin edges), Adam,
a fixed number of epochs, the weights of the epoch with the lowest validation L1 kept.
"""
from __future__ import annotations

import copy
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import pytorch_lightning as pl
import torch
import torch.nn.functional as F

from touchlab.training import make_loader
from touchlab.translation.base import ImageTranslator
from touchlab.translation.paired import PairedImages


def gradient_l1(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """L1 between the horizontal and vertical finite differences of two image batches ``[N, C, H, W]``."""
    return (F.l1_loss(a.diff(dim=-1), b.diff(dim=-1)) + F.l1_loss(a.diff(dim=-2), b.diff(dim=-2))) / 2


class TranslatorTraining(pl.LightningModule):
    """Lightning wrapper of an :class:`ImageTranslator`: ``train_l1`` / ``val_l1`` (0..1 grey scale) and the loss."""

    def __init__(self, translator: ImageTranslator, lr: float = 1e-3, gradient_weight: float = 0.0) -> None:
        super().__init__()
        self.translator, self.lr, self.gradient_weight = translator, float(lr), float(gradient_weight)

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        return self.translator(images)

    def _losses(self, batch: tuple[torch.Tensor, torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor]:
        real, sim = batch
        translated = self.translator(real)
        l1 = F.l1_loss(translated, sim)
        loss = l1 + self.gradient_weight * gradient_l1(translated, sim) if self.gradient_weight else l1
        return l1, loss

    def training_step(self, batch: tuple[torch.Tensor, torch.Tensor], batch_idx: int) -> torch.Tensor:
        l1, loss = self._losses(batch)
        self.log("train_l1", l1, on_step=False, on_epoch=True, batch_size=len(batch[0]))
        return loss

    def validation_step(self, batch: tuple[torch.Tensor, torch.Tensor], batch_idx: int) -> None:
        l1, _ = self._losses(batch)
        self.log("val_l1", l1, on_epoch=True, batch_size=len(batch[0]))

    def configure_optimizers(self) -> torch.optim.Optimizer:
        return torch.optim.Adam(self.translator.parameters(), lr=self.lr)


@dataclass
class History:
    """Per-epoch ``train_l1`` and ``val_l1`` (0..1 grey scale), seconds per epoch, and the best epoch (1-based)."""

    train_l1: list[float] = field(default_factory=list)
    val_l1: list[float] = field(default_factory=list)
    seconds: list[float] = field(default_factory=list)
    best_epoch: int = 0


class _Epochs(pl.Callback):
    """Records each epoch's losses, keeps a copy of the best weights and reports the epoch to ``report``."""

    def __init__(self, history: History, report: Callable[[int, History], None] | None) -> None:
        self.history, self.report, self.best_state, self._start = history, report, None, 0.0

    def on_train_epoch_start(self, trainer: pl.Trainer, module: pl.LightningModule) -> None:
        self._start = time.perf_counter()

    def on_train_epoch_end(self, trainer: pl.Trainer, module: TranslatorTraining) -> None:
        metrics = {k: float(v) for k, v in trainer.callback_metrics.items()}
        history = self.history
        history.train_l1.append(metrics.get("train_l1", float("nan")))
        history.val_l1.append(metrics.get("val_l1", float("nan")))
        history.seconds.append(time.perf_counter() - self._start)
        if self.best_state is None or history.val_l1[-1] < history.val_l1[history.best_epoch - 1]:
            history.best_epoch = len(history.val_l1)
            self.best_state = copy.deepcopy(module.translator.state_dict())
        if self.report is not None:
            self.report(len(history.val_l1), history)


def fit_translator(translator: ImageTranslator, train: PairedImages, val: PairedImages, epochs: int,
                   batch_size: int = 16, lr: float = 1e-3, gradient_weight: float = 0.0, seed: int = 0,
                   accelerator: str = "auto",
                   report: Callable[[int, History], None] | None = None) -> tuple[ImageTranslator, History]:
    """Train ``translator`` on ``train`` for ``epochs``, validating on ``val`` after each; returns it on the CPU in
    eval mode with the weights of its best validation epoch, and the history (``report(epoch, history)`` after
    each epoch)."""
    history = History()
    epochs_callback = _Epochs(history, report)
    trainer = pl.Trainer(max_epochs=int(epochs), accelerator=accelerator, devices=1, logger=False,
                         callbacks=[epochs_callback], enable_checkpointing=False, enable_progress_bar=False,
                         enable_model_summary=False, num_sanity_val_steps=0)
    pl.seed_everything(seed, workers=True, verbose=False)
    trainer.fit(TranslatorTraining(translator, lr, gradient_weight),
                make_loader(train, batch_size, shuffle=True, seed=seed), make_loader(val, batch_size * 4))
    translator = translator.cpu()
    if epochs_callback.best_state is not None:
        translator.load_state_dict(epochs_callback.best_state)
    translator.eval()
    return translator, history
