"""Which way each labelled pose and shear component moves a dataset's images (docs/conventions.md).

For every label column given, the least-squares slope of the press centroid, the mean pin shift and
the mean pin spin (touchlab.image_motion) on it, all columns fitted together. Run it on a real and a
simulated dataset of the same task: in one pose convention each slope has the same sign in both.

    python scripts/measure_convention.py outputs/datasets/real_surface_train.h5 --taps 1500
    python scripts/measure_convention.py outputs/datasets/sim_surface.h5
"""
from __future__ import annotations

import argparse

import numpy as np

from touchlab.dataset import open_dataset
from touchlab.image_motion import motions, slopes

COLUMNS = ("pose_z", "pose_Rx", "pose_Ry", "shear_x", "shear_y", "shear_Rz")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dataset")
    parser.add_argument("--taps", type=int, default=1000, help="first taps measured")
    parser.add_argument("--columns", nargs="+", default=list(COLUMNS))
    args = parser.parse_args()
    with open_dataset(args.dataset) as data:
        if "reference_image" not in data.attrs:
            raise SystemExit(f"{args.dataset} holds no reference_image (the sensor at rest) to measure against")
        n = min(args.taps, len(data))
        images = data.load_images(np.arange(n))[:, 0]
        rest = np.asarray(data.attrs["reference_image"], dtype=np.uint8)
        labels = {c: np.asarray(data.column(c), dtype=np.float64)[:n] for c in args.columns}
    varying = {c: v for c, v in labels.items() if np.ptp(v) > 0}
    table = slopes(motions(images, rest), varying)
    print(f"{args.dataset}: {n} taps; slope per unit label (mm or deg) of press centroid, pin shift (px), spin (rad)")
    print(f"{'label':10s} {'press_col':>10s} {'press_row':>10s} {'shift_col':>10s} {'shift_row':>10s} {'spin':>10s}")
    for column, row in table.items():
        print(f"{column:10s} " + " ".join(f"{row[m]:+10.4f}" for m in ("press_col", "press_row", "shift_col",
                                                                         "shift_row", "spin")))


if __name__ == "__main__":
    main()
