"""Model throughput: seconds per training epoch of the real trainer for each recipe (cnn_a, cnn_b) and
single-image prediction latency (all models).

Training runs ``touchlab.jobs.train.fit_torch``, the function ``touchlab train`` runs (Lightning with
validation every epoch, early stopping and best/last checkpoints), on a synthetic dataset file of
TacTip-like taps, with each recipe of ``conf/recipe`` (its batch size, learning rate and schedule) for
``--epochs`` epochs. The recipes take turns within every repeat, so load from other jobs falls on both
alike; an epoch's time is the fit's wall time over its epochs, and the table gives the median over the
repeats and the ratio to the paper's recipe per epoch and over each recipe's whole epoch budget.
Latency calls ``predict`` on one uint8 image with one torch thread. ``--readme`` rewrites the
"Models" section of benchmarks/README.md with the tables.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import os
import platform
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np
import torch
from omegaconf import OmegaConf

from touchlab.config import CONF_DIR, compose
from touchlab.dataset import DatasetWriter, open_dataset
from touchlab.jobs.train import fit_torch, model_config
from touchlab.plugins import build_kind
from touchlab.task import task_of
from touchlab.training import split_taps

README = Path(__file__).with_name("README.md")
RECIPES = ("paper_2019", "fast")  # the first is the reference of the ratios
FRAMES_PER_TAP = 7                # as `touchlab collect` keeps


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


def synthetic_dataset(path: Path, images: np.ndarray, taps: int, seed: int = 1) -> Path:
    """A dataset file of ``taps`` taps of ``FRAMES_PER_TAP`` lattice frames with random edge labels."""
    rng = np.random.default_rng(seed)
    with DatasetWriter(path, images.shape[1:], FRAMES_PER_TAP, planned_taps=taps,
                       attrs={"seed": seed, "object": "disk"}) as writer:
        for _ in range(taps):
            writer.write_tap(images[rng.integers(0, len(images), FRAMES_PER_TAP)],
                             dict(r_mm=rng.uniform(-6, 9), theta_deg=rng.uniform(-45, 45), roll_deg=0.0,
                                  pitch_deg=0.0, depth_mm=5.0, contour_index=0, object="disk"))
    return path


def model(option: str):
    return build_kind("model", OmegaConf.load(CONF_DIR / "model" / f"{option}.yaml"))


def recipe_config(recipe: str, option: str, dataset: Path, epochs: int):
    """``touchlab train``'s config for ``recipe`` and model ``option``, run for exactly ``epochs`` epochs."""
    return compose("train", [f"recipe={recipe}", f"model={option}", f"path={dataset}", f"max_epochs={epochs}",
                             f"patience={epochs}", "tracking.enabled=false", "accelerator=cpu"])


def epoch_seconds(recipe: str, option: str, dataset: Path, epochs: int, workdir: Path) -> tuple[float, int]:
    """Seconds per epoch of one ``fit_torch`` run (validation and checkpoints included), and its epochs."""
    cfg = recipe_config(recipe, option, dataset, epochs)
    task = task_of(cfg.task)
    model_cfg = model_config(cfg, task)
    with open_dataset(dataset) as data, tempfile.TemporaryDirectory(dir=workdir) as checkpoints:
        train_taps, val_taps = split_taps(len(data), float(cfg.val_fraction), seed=int(cfg.seed))
        began = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()):  # fit_torch prints a line per epoch
            _, metrics = fit_torch(build_kind("model", model_cfg), data, train_taps, val_taps, cfg,
                                   Path(checkpoints), None, model_cfg)
        seconds = time.perf_counter() - began
    ran = int(metrics["epochs"])
    return seconds / max(ran, 1), ran


def training_table(dataset: Path, epochs: int, repeats: int, workdir: Path) -> str:
    """Seconds per epoch of each model and recipe (median, min-max over ``repeats``) and the ratios."""
    recipes = {r: compose("train", [f"recipe={r}"]) for r in RECIPES}
    budgets = {r: int(cfg.max_epochs) for r, cfg in recipes.items()}
    batches = {r: int(cfg.batch_size) for r, cfg in recipes.items()}
    epoch_seconds(RECIPES[-1], "cnn_a", dataset, 1, workdir)  # the process's first fit runs slow: discard it
    lines = [f"{'model':<6} {'recipe':<11} {'batch':>5} {'budget':>6} {'s/epoch (median, min-max)':>26} "
             f"{'ratio/epoch':>11} {'ratio/budget':>12}"]
    for option in ("cnn_a", "cnn_b"):
        times: dict[str, list[float]] = {r: [] for r in RECIPES}
        for _ in range(repeats):
            for recipe in RECIPES:
                times[recipe].append(epoch_seconds(recipe, option, dataset, epochs, workdir)[0])
        reference = float(np.median(times[RECIPES[0]]))
        for recipe in RECIPES:
            t = np.array(times[recipe])
            ratio = float(np.median(t)) / reference
            lines.append(f"{option:<6} {recipe:<11} {batches[recipe]:>5} {budgets[recipe]:>6} "
                         f"{f'{np.median(t):.2f} ({t.min():.2f}-{t.max():.2f})':>26} {ratio:>11.2f} "
                         f"{ratio * budgets[recipe] / budgets[RECIPES[0]]:>12.2f}")
    return "\n".join(lines)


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
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--taps", type=int, default=200, help="taps of the synthetic dataset (80 %% train, 20 %% validation)")
    parser.add_argument("--epochs", type=int, default=2, help="epochs of every timed fit")
    parser.add_argument("--repeats", type=int, default=3, help="timed fits per model and recipe")
    parser.add_argument("--calls", type=int, default=300, help="timed single-image predictions per model")
    parser.add_argument("--readme", action="store_true", help="write the tables into benchmarks/README.md")
    args = parser.parse_args()

    images = lattice_images(64)
    threads = torch.get_num_threads()
    with tempfile.TemporaryDirectory() as folder:
        dataset = synthetic_dataset(Path(folder) / "bench.h5", images, args.taps)
        training = training_table(dataset, args.epochs, args.repeats, Path(folder))
    torch.set_num_threads(1)
    rng = np.random.default_rng(1)
    targets = np.stack([rng.uniform(-6, 9, len(images)), rng.uniform(-45, 45, len(images))], 1)
    lines = [f"{'model':<10} {'params':>7} {'predict ms (median, p90)':>25}"]
    for option in ("cnn_a", "cnn_b", "pin_bayes"):
        predictor = model(option)
        if option == "pin_bayes":
            predictor.fit(images, targets)
            params = "-"
        else:
            predictor.eval()  # as load_checkpoint returns it; predict() on a train-mode model adds ~0.1 ms of mode switching
            params = str(sum(p.numel() for p in predictor.parameters()))
        med, p90 = latency_ms(predictor, images[:1], args.calls)
        lines.append(f"{option:<10} {params:>7} {med:>12.3f} ({p90:.3f})")
    table = training + "\n\n" + "\n".join(lines)
    train_taps = len(split_taps(args.taps)[0])
    setup = (f"train: {threads} torch threads, {train_taps} train / {args.taps - train_taps} validation taps × "
             f"{FRAMES_PER_TAP} frames, {args.epochs} epochs per fit, median of {args.repeats} fits per model "
             f"and recipe after 1 warm-up fit; predict: 1 thread, batch of 1, {args.calls} calls after 20 warm-up")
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
### `bench_model.py` — training time per epoch of each recipe, and prediction latency

```
.venv/bin/python benchmarks/bench_model.py            # add --readme to rewrite this section
```

Models as configured in `conf/model/` (cnn_a: conv channels 8-16-16-16-16 with 2×2 max-pool after
each, dense 32; cnn_b: one unpooled 8-channel conv stage in front, trained with ±3 px shifts;
pin_bayes: blob detection + naive Bayes over a 15×18 (r, θ) grid). Training is `touchlab train`'s own
code path (`touchlab.jobs.train.fit_torch`: validation, early stopping and checkpoints included) on
a synthetic dataset of TacTip-like 128×128 frames, once per recipe of `conf/recipe` in turn; *budget*
is the recipe's `max_epochs`, *ratio/epoch* the time of an epoch over the paper_2019 recipe's, and
*ratio/budget* that over whole budgets (early stopping may end either sooner). CNN latency is for a
model in eval mode (as `touchlab.training.load_checkpoint` returns it).

Setup: {setup}.

#### Measured

Machine: {machine}. Other load on the machine changes these figures; rerun the command to compare.

```
{table}
```
"""


if __name__ == "__main__":
    main()
