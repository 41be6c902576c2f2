"""Figures people look at instead of reading numbers: dataset previews and error plots."""
from __future__ import annotations

from collections.abc import Sequence
from itertools import combinations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from touchlab.task import Target, Task, task_of  # noqa: E402


def show_frame(ax: plt.Axes, image: np.ndarray) -> None:
    """Draw one tactile frame: grey ``[H, W]`` on a 0..255 grey scale, ``[H, W, C]`` in its colours
    (the first three channels; a single channel as grey)."""
    image = np.asarray(image)
    if image.ndim == 3 and image.shape[2] == 1:
        image = image[..., 0]
    if image.ndim == 2:
        ax.imshow(image, cmap="gray", vmin=0, vmax=255)
    else:
        ax.imshow(image[..., :3])


def dataset_preview(data, taps: int = 8, task: Task | None = None) -> plt.Figure:
    """Peak frames of the first ``taps`` taps with their labels, beside the coverage of the task's first
    two targets (default edge_2d: r, θ)."""
    task = task_of(task)
    taps = max(1, min(taps, len(data)))
    frames = data.frames
    images = data.load_images(range(taps))
    labels = data.targets(task)
    fig = plt.figure(figsize=(1.4 * frames + 4.5, 1.4 * taps))
    grid = fig.add_gridspec(taps, frames + 4, wspace=0.15)
    for i in range(taps):
        for j in range(frames):
            ax = fig.add_subplot(grid[i, j])
            show_frame(ax, images[i, j])
            ax.set_xticks([])
            ax.set_yticks([])
            if j == 0:
                ax.set_ylabel("\n".join(f"{t.symbol}={labels[i, k]:.{1 if t.unit == 'mm' else 0}f}"
                                        f"{'°' if t.unit == 'deg' else ''}" for k, t in enumerate(task.targets)),
                              fontsize=7)
    ax = fig.add_subplot(grid[:, frames + 1:])
    y = labels[:, 1] if len(task.targets) > 1 else np.zeros(len(labels))
    ax.scatter(labels[:, 0], y, s=4, alpha=0.6)
    ax.set_xlabel(axis_label(task.targets[0]).removeprefix("true "))
    if len(task.targets) > 1:
        ax.set_ylabel(axis_label(task.targets[1], note=False).removeprefix("true "))
    ax.set_title(f"{len(data)} taps")
    fig.suptitle(f"dataset preview: {data.path.name}")
    return fig


def moving_average(x: np.ndarray, y: np.ndarray, window: int) -> tuple[np.ndarray, np.ndarray]:
    """``y`` averaged over ``window`` neighbours in order of ``x`` (the paper's Fig. 6 red curve)."""
    order = np.argsort(x)
    window = max(1, min(window, len(x)))
    kernel = np.ones(window) / window
    smooth = np.convolve(y[order], kernel, mode="valid")
    xs = np.convolve(x[order], kernel, mode="valid")
    return xs, smooth


def axis_label(target: Target, note: bool = True) -> str:
    """``true r (mm, + = off the object)``, ``true θ (deg)``, ``true z (mm)``: a target's true-value axis."""
    notes = {"r": ", + = off the object"} if note else {}
    return f"true {target.symbol} ({target.unit}{notes.get(target.name, '')})"


def error_heatmaps(task: Task, true: np.ndarray, err: np.ndarray, bins: tuple[int, int] = (15, 18)) -> plt.Figure:
    """Mean absolute error of every target over the true values of every pair of targets (the paper's Fig. 5:
    for edge_2d, |r error| and |θ error| over true (r, θ)); a row per pair, a column per target's error."""
    pairs = list(combinations(range(len(task.targets)), 2)) or [(0, 0)]
    n = len(task.targets)
    scale = 1.0 if n <= 2 else 0.7
    fig, axes = plt.subplots(len(pairs), n, figsize=(5.5 * n * scale, 4.2 * len(pairs) * scale),
                             constrained_layout=True, squeeze=False)
    for row, (i, j) in zip(axes, pairs):
        x_target, y_target = task.targets[i], task.targets[j]
        for ax, k in zip(row, range(n)):
            target = task.targets[k]
            total, xe, ye = np.histogram2d(true[:, i], true[:, j], bins=bins, weights=np.abs(err[:, k]))
            count, _, _ = np.histogram2d(true[:, i], true[:, j], bins=(xe, ye))
            with np.errstate(invalid="ignore", divide="ignore"):
                mean = total / count
            mesh = ax.pcolormesh(xe, ye, mean.T, cmap="viridis", shading="flat")
            fig.colorbar(mesh, ax=ax, label=f"mean |error| ({target.unit})")
            ax.set_xlabel(axis_label(x_target))
            ax.set_ylabel(axis_label(y_target))
            ax.set_title(f"{target.symbol} error")
    return fig


def error_against_r(task: Task, true: np.ndarray, err: np.ndarray, window: int,
                    central_band: float | None = None) -> plt.Figure:
    """Every target's |error| against each target's true value, with a moving-average curve (the paper's
    Fig. 6: for edge_2d the first row, |r error| and |θ error| against true r, with the central band shaded).

    A column per target's error, a row per true-value axis, the central band's target first.
    """
    n = len(task.targets)
    order = [task.central_index, *(k for k in range(n) if k != task.central_index)]
    band = task.central.max_abs if central_band is None else central_band
    fig, axes = plt.subplots(n, n, figsize=(5.5 * n, 4 * n), constrained_layout=True, squeeze=False)
    for row, i in zip(axes, order):
        x_target = task.targets[i]
        for ax, k in zip(row, range(n)):
            target = task.targets[k]
            ax.scatter(true[:, i], np.abs(err[:, k]), s=2, alpha=0.25, color="tab:blue", label="frames")
            xs, smooth = moving_average(true[:, i], np.abs(err[:, k]), window)
            ax.plot(xs, smooth, color="red", lw=2, label=f"{window}-point moving average")
            if i == task.central_index:  # shaded where it holds data, so the axis keeps the data's range
                centre, x = task.central.centre, true[:, i]
                low, high = max(centre - band, x.min()), min(centre + band, x.max())
                if low < high:
                    ax.axvspan(low, high, color="0.9", zorder=-1, label="central band")
            ax.set_xlabel(axis_label(x_target, note=False))
            ax.set_ylabel(f"|error| ({target.unit})")
            ax.set_title(f"{target.symbol} error")
            ax.legend(loc="upper left", fontsize=8)
    return fig


def follow_trajectory(outline: np.ndarray, closed: bool, xy: np.ndarray, yaw: np.ndarray, title: str,
                      every: int = 4, tick_mm: float = 6.0) -> plt.Figure:
    """A contour-following run like the paper's Figs 7–11: outline, contacts, orientation, start and end.

    ``outline`` and ``xy`` are in metres (plotted in mm); ``yaw`` (radians) is drawn every
    ``every`` contacts as a tick of ``tick_mm`` pointing along the sensor's (predicted) outward normal.
    """
    outline_mm, path_mm = np.asarray(outline) * 1e3, np.asarray(xy) * 1e3
    if closed:
        outline_mm = np.vstack([outline_mm, outline_mm[:1]])
    fig, ax = plt.subplots(figsize=(6, 6), constrained_layout=True)
    ax.plot(outline_mm[:, 0], outline_mm[:, 1], color="0.2", lw=2, label="object edge")
    ax.plot(path_mm[:, 0], path_mm[:, 1], ".-", color="tab:blue", ms=3, lw=0.8, label="sensor path")
    shown = np.arange(0, len(path_mm), max(1, int(every)))
    ax.quiver(path_mm[shown, 0], path_mm[shown, 1], np.cos(yaw[shown]), np.sin(yaw[shown]), color="tab:red",
              angles="xy", scale_units="xy", scale=1.0 / tick_mm, width=0.004, label="sensor orientation")
    ax.plot(*path_mm[0], "o", color="tab:green", ms=9, label="start")
    ax.plot(*path_mm[-1], "s", color="tab:orange", ms=9, label="end")
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(title, fontsize=9)
    ax.legend(loc="best", fontsize=7)
    return fig


def pin_field_quiver(reference_pins: np.ndarray, panels: list[tuple[str, list[tuple[str, np.ndarray, str]]]],
                     image_shape: tuple[int, int], scale: float = 1.0) -> plt.Figure:
    """Pin-displacement fields as arrows from the rest pins, several fields overlaid per panel.

    ``panels`` is a list of (title, [(label, field (pins, 2) px, colour), ...]); image coordinates
    (column right, row down), arrows ``scale`` times their pixel length.
    """
    columns = min(4, len(panels))
    rows = -(-len(panels) // columns)
    fig, axes = plt.subplots(rows, columns, figsize=(3.4 * columns, 3.5 * rows), squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    x, y = reference_pins[:, 0], reference_pins[:, 1]
    for ax, (title, fields) in zip(axes.flat, panels):
        ax.scatter(x, y, s=3, c="0.6")
        for label, field, colour in fields:
            ax.quiver(x, y, field[:, 0] * scale, field[:, 1] * scale, color=colour, angles="xy",
                      scale_units="xy", scale=1.0, width=0.006, label=label)
        ax.set_xlim(0, image_shape[1])
        ax.set_ylim(image_shape[0], 0)
        ax.set_aspect("equal")
        ax.set_title(title, fontsize=8)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    return fig


def translation_examples(real: np.ndarray, translated: np.ndarray, sim: np.ndarray,
                         taps: Sequence[int] | None = None) -> plt.Figure:
    """Held-out pairs side by side, one row each: the real image | the translator's image of it | the sim image."""
    return image_rows([(f"tap {int(taps[i])}" if taps is not None else "",
                        [("real", real[i]), ("translated", translated[i]), ("sim", sim[i])]) for i in range(len(real))])


def image_rows(rows: list[tuple[str, list[tuple[str, np.ndarray]]]]) -> plt.Figure:
    """Tactile frames side by side, one row per ``(row title, [(panel title, image), ...])`` (e.g. a real tap,
    the sim before and after calibration)."""
    columns = max(len(panels) for _, panels in rows)
    fig, axes = plt.subplots(len(rows), columns, figsize=(2.6 * columns, 2.8 * len(rows)), squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for axes_row, (row_title, panels) in zip(axes, rows):
        for ax, (title, image) in zip(axes_row, panels):
            show_frame(ax, image)
            ax.set_title(title, fontsize=7)
        axes_row[0].text(-0.08, 0.5, row_title, transform=axes_row[0].transAxes, rotation=90, ha="right",
                         va="center", fontsize=7)
    fig.tight_layout()
    return fig
