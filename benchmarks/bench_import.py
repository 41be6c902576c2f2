"""Images per second of ``touchlab import`` on 445×440 PNGs in the Bristol layouts, generated here.

Usage: .venv/bin/python benchmarks/bench_import.py [--images 300] [--repeats 5]
Writes ``--images`` TacTip-like 445×440 (W×H) PNGs (a hexagonal grid of bright pins with noise) and a
targets.csv with the six pose and six shear columns into a temporary folder, twice: as
``processed_images/`` (already binary: only resized to 128×128) and as raw grey ``images/`` with a
``sensor_image_params.json`` (crop 420×420, adaptive threshold [61, 5], circle mask 210 px, resize).
Each repeat imports the whole folder into a new dataset file (PNG decode, preprocessing, gzip HDF5
write, one image at a time) and the rate is images over the wall time of :func:`import_bristol`.
"""
from __future__ import annotations

import argparse
import json
import platform
import statistics
import tempfile
from pathlib import Path

import cv2
import numpy as np

from touchlab.importers.bristol import import_bristol

WIDTH, HEIGHT = 445, 440
PARAMS = {"bbox": [12, 10, 432, 430], "thresh": [61, 5], "circle_mask_radius": 210, "gray": True}
COLUMNS = ["pose_x", "pose_y", "pose_z", "pose_Rx", "pose_Ry", "pose_Rz",
           "shear_x", "shear_y", "shear_z", "shear_Rx", "shear_Ry", "shear_Rz"]


def tactip_like(rng: np.random.Generator, binary: bool) -> np.ndarray:
    """A grey 445×440 frame of ~330 pins shifted a little at random, with camera noise."""
    frame = np.full((HEIGHT, WIDTH), 70, np.uint8)
    shift = rng.normal(0, 2, 2)
    for row, y in enumerate(range(20, HEIGHT - 10, 21)):
        for x in range(20 + 10 * (row % 2), WIDTH - 10, 21):
            if (x - WIDTH / 2) ** 2 + (y - HEIGHT / 2) ** 2 < 200 ** 2:
                cv2.circle(frame, (int(x + shift[0]), int(y + shift[1])), 6, 210, -1)
    frame = cv2.add(frame, rng.normal(0, 8, frame.shape).clip(0, 255).astype(np.uint8))
    return np.where(frame > 140, 255, 0).astype(np.uint8) if binary else frame


def make_folder(root: Path, images: int, raw: bool) -> Path:
    image_dir = root / ("images" if raw else "processed_images")
    image_dir.mkdir(parents=True)
    rng = np.random.default_rng(0)
    lines = [",".join(["sensor_image", "object_label", *COLUMNS])]
    for k in range(images):
        cv2.imwrite(str(image_dir / f"image_{k + 1}.png"), tactip_like(rng, binary=not raw))
        lines.append(",".join([f"image_{k + 1}.png", "surface", *(f"{v:.6f}" for v in rng.uniform(-5, 5, 12))]))
    (root / "targets.csv").write_text("\n".join(lines) + "\n")
    (root / ("sensor_image_params.json" if raw else "processed_image_params.json")).write_text(json.dumps(PARAMS))
    return root


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--images", type=int, default=300, help="images per folder")
    parser.add_argument("--repeats", type=int, default=5, help="timed imports per layout (median reported)")
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {platform.processor() or platform.platform()}, "
          f"python {platform.python_version()}, opencv {cv2.__version__}")
    print(f"{'layout':<32}{'images/s (median)':>19}{'min':>9}{'max':>9}   repeats x images")
    with tempfile.TemporaryDirectory() as tmp:
        for label, raw in (("processed_images (resize)", False), ("images + params (crop/thr/mask)", True)):
            folder = make_folder(Path(tmp) / label.split()[0], args.images, raw)
            rates = []
            for repeat in range(args.repeats + 1):  # the first import warms the page cache up
                summary = import_bristol(folder, Path(tmp) / f"out_{raw}_{repeat}.h5", progress=False)
                if repeat:
                    rates.append(summary.images_per_s)
            print(f"{label:<32}{statistics.median(rates):>19.0f}{min(rates):>9.0f}{max(rates):>9.0f}"
                  f"   {args.repeats} x {args.images}")


if __name__ == "__main__":
    main()
