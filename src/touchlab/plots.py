"""Figures people look at instead of reading numbers: dataset previews and error plots."""
from __future__ import annotations

from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def dataset_preview(data, taps: int = 8, columns: Sequence[str] = ("r_mm", "theta_deg")) -> plt.Figure:
    """Peak frames of the first ``taps`` taps with their labels, beside the coverage of the first two
    of ``columns`` (the task's label columns; (r, θ) for the paper's)."""
    taps = max(1, min(taps, len(data)))
    frames = data.frames
    images = data.load_images(range(taps))
    labels = data.labels
    columns = [c for c in columns if c in labels] or ["r_mm", "theta_deg"]
    fig = plt.figure(figsize=(1.4 * frames + 4.5, 1.4 * taps))
    grid = fig.add_gridspec(taps, frames + 4, wspace=0.15)
    for i in range(taps):
        for j in range(frames):
            ax = fig.add_subplot(grid[i, j])
            ax.imshow(images[i, j], cmap="gray", vmin=0, vmax=255)
            ax.set_xticks([])
            ax.set_yticks([])
            if j == 0:
                ax.set_ylabel("\n".join(_label_text(c, labels[c][i]) for c in columns), fontsize=7)
    ax = fig.add_subplot(grid[:, frames + 1:])
    x, y = columns[0], columns[1 % len(columns)]
    ax.scatter(labels[x], labels[y], s=4, alpha=0.6)
    ax.set_xlabel(PREVIEW_AXES.get(x, (x, ""))[1] or x)
    ax.set_ylabel(PREVIEW_AXES.get(y, (y, ""))[1] or y)
    ax.set_title(f"{len(data)} taps")
    fig.suptitle(f"dataset preview: {data.path.name}")
    return fig


# label column → (short name, axis label) in the preview
PREVIEW_AXES = {"r_mm": ("r", "r (mm, + = off the object)"), "theta_deg": ("θ", "θ (deg)"),
                "depth_mm": ("z", "depth z (mm)"), "roll_deg": ("Rx", "roll Rx (deg)"),
                "pitch_deg": ("Ry", "pitch Ry (deg)")}


def _label_text(column: str, value: float) -> str:
    """``r=3.6`` for a length, ``θ=-21°`` for an angle."""
    short = PREVIEW_AXES.get(column, (column, ""))[0]
    return f"{short}={value:.0f}°" if column.endswith("_deg") or "_R" in column else f"{short}={value:.1f}"


def moving_average(x: np.ndarray, y: np.ndarray, window: int) -> tuple[np.ndarray, np.ndarray]:
    """``y`` averaged over ``window`` neighbours in order of ``x`` (the paper's Fig. 6 red curve)."""
    order = np.argsort(x)
    window = max(1, min(window, len(x)))
    kernel = np.ones(window) / window
    smooth = np.convolve(y[order], kernel, mode="valid")
    xs = np.convolve(x[order], kernel, mode="valid")
    return xs, smooth


def error_heatmaps(r: np.ndarray, theta: np.ndarray, err_r: np.ndarray, err_theta: np.ndarray,
                   bins: tuple[int, int] = (15, 18)) -> plt.Figure:
    """Mean absolute error over true (r, θ) as two heat maps (the paper's Fig. 5)."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    for ax, err, label, unit in ((axes[0], err_r, "position error", "mm"), (axes[1], err_theta, "rotation error", "deg")):
        total, xe, ye = np.histogram2d(r, theta, bins=bins, weights=np.abs(err))
        count, _, _ = np.histogram2d(r, theta, bins=(xe, ye))
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = total / count
        mesh = ax.pcolormesh(xe, ye, mean.T, cmap="viridis", shading="flat")
        fig.colorbar(mesh, ax=ax, label=f"mean |error| ({unit})")
        ax.set_xlabel("true r (mm, + = off the object)")
        ax.set_ylabel("true θ (deg)")
        ax.set_title(label)
    return fig


def error_against_r(r: np.ndarray, err_r: np.ndarray, err_theta: np.ndarray, window: int) -> plt.Figure:
    """|error| against true r with a moving-average curve (the paper's Fig. 6)."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    for ax, err, label, unit in ((axes[0], err_r, "position error", "mm"), (axes[1], err_theta, "rotation error", "deg")):
        ax.scatter(r, np.abs(err), s=2, alpha=0.25, color="tab:blue", label="frames")
        xs, smooth = moving_average(r, np.abs(err), window)
        ax.plot(xs, smooth, color="red", lw=2, label=f"{window}-point moving average")
        ax.axvspan(-3, 3, color="0.9", zorder=-1, label="central band")
        ax.set_xlabel("true r (mm)")
        ax.set_ylabel(f"|error| ({unit})")
        ax.set_title(label)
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
