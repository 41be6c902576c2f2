"""Model throughput: training images/s (cnn_a, cnn_b) and single-image prediction latency (all models).

Training runs the real Lightning loop (EdgePoseRegressor + make_loader) on in-memory 128×128 frames;
latency calls ``predict`` on one uint8 image with one torch thread. Prints a table; ``--readme``
rewrites the "Models" section of benchmarks/README.md with it.
"""
from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import cv2
import numpy as np
import pytorch_lightning as pl
import torch
from omegaconf import OmegaConf

from touchlab.config import CONF_DIR
from touchlab.dataset import FrameDataset
from touchlab.plugins import build_kind
from touchlab.training import EdgePoseRegressor, make_loader

README = Path(__file__).with_name("README.md")


class EpochTimer(pl.Callback):
    """Wall time of every training epoch."""

    def __init__(self) -> None:
        self.times: list[float] = []

    def on_train_epoch_start(self, trainer: pl.Trainer, module: pl.LightningModule) -> None:
        self._start = time.perf_counter()

    def on_train_epoch_end(self, trainer: pl.Trainer, module: pl.LightningModule) -> None:
        self.times.append(time.perf_counter() - self._start)


def lattice_images(n: int, seed: int = 0) -> np.ndarray:
    """TacTip-like test frames: 127-ish bright dots on a jittered hexagonal lattice, noisy."""
    rng = np.random.default_rng(seed)
    ys, xs = np.meshgrid(np.arange(10, 120, 10.0), np.arange(10, 120, 10.0), indexing="ij")
    xs = xs + 5 * (np.arange(len(ys))[:, None] % 2)
    out = np.empty((n, 128, 128), np.uint8)
    for i in range(n):
        image = np.zeros((128, 128), np.uint8)
        for x, y in zip(xs.ravel() + rng.normal(0, 0.7, xs.size), ys.ravel() + rng.normal(0, 0.7, ys.size)):
            cv2.circle(image, (int(x * 16), int(y * 16)), 48, 220, -1, cv2.LINE_AA, shift=4)
        out[i] = np.clip(image + rng.normal(0, 3, image.shape), 0, 255).astype(np.uint8)
    return out


def model(option: str):
    return build_kind("model", OmegaConf.load(CONF_DIR / "model" / f"{option}.yaml"))


def training_rate(option: str, frames: FrameDataset, epochs: int, batch_size: int) -> tuple[float, float, float]:
    """Median, min and max training images/s over the epochs after the first (warm-up)."""
    timer = EpochTimer()
    regressor = EdgePoseRegressor(model(option))
    regressor.fit_normalisation(frames.targets)
    trainer = pl.Trainer(max_epochs=epochs, accelerator="cpu", devices=1, logger=False, callbacks=[timer],
                         enable_checkpointing=False, enable_progress_bar=False, enable_model_summary=False,
                         limit_val_batches=0)
    trainer.fit(regressor, make_loader(frames, batch_size, shuffle=True))
    rates = len(frames) / np.array(timer.times[1:])
    return float(np.median(rates)), float(rates.min()), float(rates.max())


def latency_ms(predictor, image: np.ndarray, calls: int) -> tuple[float, float]:
    """Median and 90th-percentile milliseconds of ``predictor.predict`` on one image."""
    for _ in range(20):
        predictor.predict(image)
    times = []
    for _ in range(calls):
        start = time.perf_counter()
        predictor.predict(image)
        times.append(time.perf_counter() - start)
    return float(np.median(times) * 1e3), float(np.percentile(times, 90) * 1e3)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", type=int, default=1024, help="training frames per epoch")
    parser.add_argument("--epochs", type=int, default=4, help="epochs (the first is warm-up)")
    parser.add_argument("--batch-size", type=int, default=32)
    parser.add_argument("--calls", type=int, default=300, help="timed single-image predictions per model")
    parser.add_argument("--readme", action="store_true", help="write the table into benchmarks/README.md")
    args = parser.parse_args()

    images = lattice_images(64)
    rng = np.random.default_rng(1)
    train_images = images[rng.integers(0, len(images), args.frames)]
    targets = np.stack([rng.uniform(-6, 9, args.frames), rng.uniform(-45, 45, args.frames)], 1)
    frames = FrameDataset(train_images, targets, np.arange(args.frames))

    threads = torch.get_num_threads()
    lines = [f"{'model':<10} {'params':>7} {'train img/s (median, min-max)':>31} {'predict ms (median, p90)':>25}"]
    rows = {}
    training_rate("cnn_a", frames, 2, args.batch_size)  # the process's first fit runs ~30 % slow: discard it
    for option in ("cnn_a", "cnn_b"):
        torch.set_num_threads(threads)
        rows[option] = training_rate(option, frames, args.epochs, args.batch_size)
    torch.set_num_threads(1)
    for option in ("cnn_a", "cnn_b", "pin_bayes"):
        predictor = model(option)
        if option == "pin_bayes":
            predictor.fit(images, targets[: len(images)])
            params = "-"
        else:
            predictor.eval()  # as load_checkpoint returns it; predict() on a train-mode model adds ~0.1 ms of mode switching
            params = str(sum(p.numel() for p in predictor.parameters()))
        med, p90 = latency_ms(predictor, images[:1], args.calls)
        train = rows.get(option)
        train_text = f"{train[0]:.0f} ({train[1]:.0f}-{train[2]:.0f})" if train else "- (fit: histogram counts)"
        lines.append(f"{option:<10} {params:>7} {train_text:>31} {med:>12.3f} ({p90:.3f})")
    table = "\n".join(lines)
    setup = (f"train: {threads} torch threads, batch {args.batch_size}, {args.frames} frames/epoch, "
             f"median of {args.epochs - 1} epochs after 1 warm-up; predict: 1 thread, batch of 1, "
             f"{args.calls} calls after 20 warm-up")
    print(setup)
    print(table)
    if args.readme:
        write_readme(table, setup)


def write_readme(table: str, setup: str) -> None:
    """Replace (or add) the "## Models" section of benchmarks/README.md."""
    text = README.read_text() if README.exists() else "# Benchmarks\n"
    head, marker, rest = text.partition("\n## Models\n")
    tail = rest[rest.find("\n## ") + 1:] if marker and "\n## " in rest else ""
    machine = f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, torch {torch.__version__}"
    section = (SECTION.format(setup=setup, table=table, machine=machine)).rstrip() + "\n"
    README.write_text(head.rstrip() + "\n\n## Models\n" + section + ("\n" + tail if tail else ""))


SECTION = """
### `bench_model.py` — CNN training throughput and prediction latency

```
.venv/bin/python benchmarks/bench_model.py            # add --readme to rewrite this section
```

Models as configured in `conf/model/` (cnn_a: conv channels 8-16-16-16-16 with 2×2 max-pool after
each, dense 32; cnn_b: one unpooled 8-channel conv stage in front, trained with ±3 px shifts;
pin_bayes: blob detection + naive Bayes over a 15×18 (r, θ) grid). Synthetic TacTip-like 128×128
frames (the numbers do not depend on image content for the CNNs). CNN latency is for a model in
eval mode (as `touchlab.training.load_checkpoint` returns it).

Setup: {setup}.

#### Measured

Machine: {machine}. Other load on the machine changes these figures; rerun the command to compare.

```
{table}
```
"""


if __name__ == "__main__":
    main()
