"""How a TacTip's pins answer each label: per-label response maps of a real dataset against simulated ones.

Each set's pins are tracked from its own rest places (``touchlab.pin_images``), and each pin's displacement is
fitted, over the taps, as a linear function of the labels (depth per mm, tilts per 10°, shears per 5 mm or 5°).
The fitted maps are smoothed onto one grid and compared per label: the cosine between the real and the
simulated map (1: the pins move the same way) and the ratio of their sizes (1: as far). A simulated set must
hold the real set's first ``--taps`` poses (``touchlab collect poses_from=<real> taps=N``), so both are fitted
on the same labels; only those labelled real taps are read (the sim-to-real budget of issue 28 is 200).

    python scripts/pin_response.py outputs/datasets/real_surface_train.h5 sim_a.h5 sim_b.h5 --plot maps.png
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from touchlab.dataset import open_dataset
from touchlab.errors import TouchlabError
from touchlab.pin_images import disc_grid, pin_centroids, rest_pins, smooth_field, track_pins

LABELS = (("pose_z", 1.0, 3.0), ("pose_Rx", 10.0, 0.0), ("pose_Ry", 10.0, 0.0),
          ("shear_x", 5.0, 0.0), ("shear_y", 5.0, 0.0), ("shear_Rz", 5.0, 0.0))  # (column, per, centred at)
REST_TAPS = 8  # the shallowest taps a set's rest pins are taken from
MIN_TRACKED = 30  # taps a pin must be tracked in for its fit


def design(path: Path, taps: int) -> tuple[np.ndarray, list[str]]:
    """The fit's design matrix ``(taps, labels + 1)`` of the labels the dataset has, scaled, and their names."""
    with open_dataset(path) as data:
        columns, names = [], []
        for name, per, centre in LABELS:
            try:
                columns.append((np.asarray(data.column(name), dtype=float)[:taps] - centre) / per)
                names.append(name)
            except TouchlabError:  # a label the dataset does not have is left out of the fit
                continue
    return np.column_stack(columns + [np.ones(len(columns[0]))]), names


def response_maps(path: Path, taps: int, matrix: np.ndarray, radius_px: float, grid: np.ndarray) -> np.ndarray:
    """``(labels, grid points, 2)`` the fitted pixel displacement per scaled unit of each label."""
    with open_dataset(path) as data:
        images = np.asarray(data.images[:taps, data.frames // 2])
    depths = matrix[:, 0]
    rest, spacing = rest_pins([images[k] for k in np.argsort(depths, kind="stable")[:REST_TAPS]], radius_px)
    moves = np.stack([track_pins(rest, pin_centroids(image, radius_px), spacing) for image in images])
    coefficients = np.full((len(rest), matrix.shape[1], 2), np.nan)
    for pin in range(len(rest)):
        seen = ~np.isnan(moves[:, pin, 0])
        if seen.sum() >= MIN_TRACKED:
            coefficients[pin] = np.linalg.lstsq(matrix[seen], moves[seen, pin], rcond=None)[0]
    return np.stack([smooth_field(rest, coefficients[:, j], grid, spacing)[0] for j in range(matrix.shape[1] - 1)])


def compare(real: np.ndarray, sim: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per label: the cosine between the two maps and the ratio of their sizes (sim over real)."""
    dot = (real * sim).sum(axis=(1, 2))
    size_real, size_sim = np.sqrt((real ** 2).sum(axis=(1, 2))), np.sqrt((sim ** 2).sum(axis=(1, 2)))
    return dot / np.maximum(size_real * size_sim, 1e-12), size_sim / np.maximum(size_real, 1e-12)


def plot(path: Path, grid: np.ndarray, maps: dict[str, np.ndarray], names: list[str]) -> None:
    """One row of quiver plots per set, one column per label."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(len(maps), len(names), figsize=(3 * len(names), 3 * len(maps)), squeeze=False)
    for row, (title, field) in enumerate(maps.items()):
        for j, name in enumerate(names):
            ax = axes[row, j]
            ax.quiver(grid[:, 0], grid[:, 1], field[j, :, 0], -field[j, :, 1], angles="xy", scale_units="xy", scale=0.1)
            ax.set_xlim(0, 128), ax.set_ylim(128, 0), ax.set_aspect("equal"), ax.set_xticks([]), ax.set_yticks([])
            ax.set_title(f"{title}: {name}", fontsize=8)
    fig.suptitle("pin displacement per mm of depth, 10° of tilt, 5 mm / 5° of shear (arrows ×10)")
    fig.tight_layout()
    fig.savefig(path, dpi=80)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("real", type=Path, help="the real dataset (its first --taps labelled taps are read)")
    parser.add_argument("sims", type=Path, nargs="*", help="simulated datasets at the real set's first --taps poses")
    parser.add_argument("--taps", type=int, default=200)
    parser.add_argument("--radius-px", type=float, default=60.0, help="pins within this of the image centre")
    parser.add_argument("--plot", type=Path, default=None, help="write the maps as quiver plots here")
    args = parser.parse_args()
    matrix, names = design(args.real, args.taps)
    with open_dataset(args.real) as data:
        grid = disc_grid(tuple(data.image_shape), args.radius_px - 4, 6.0)
    real = response_maps(args.real, args.taps, matrix, args.radius_px, grid)
    maps = {args.real.stem: real}
    print(f"labels: {', '.join(names)} (per 1 mm depth, 10° tilt, 5 mm / 5° shear); {args.taps} taps")
    for sim_path in args.sims:
        sim = response_maps(sim_path, args.taps, matrix, args.radius_px, grid)
        cosine, ratio = compare(real, sim)
        maps[sim_path.stem] = sim
        print(f"{sim_path}: cosine " + " ".join(f"{c:+.2f}" for c in cosine)
              + " | size ratio " + " ".join(f"{r:.2f}" for r in ratio))
    if args.plot:
        plot(args.plot, grid, maps, names)
        print(f"maps -> {args.plot}")


if __name__ == "__main__":
    main()
