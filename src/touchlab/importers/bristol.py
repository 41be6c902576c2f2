"""Import the Bristol tactile tools' image-folder layout: ``images/image_N.png`` plus ``targets.csv``.

``targets.csv`` has a ``sensor_image`` column (file names under ``images/``) and pose columns
``pose_1 … pose_6`` (positions in mm, angles in degrees); two chosen columns become r and θ.
"""
from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np

from touchlab.dataset import DatasetWriter
from touchlab.errors import TouchlabError


def import_bristol(
    folder: str | Path,
    out_path: str | Path,
    r_column: str,
    theta_column: str,
    image_size: Sequence[int] = (128, 128),
    r_sign: float = 1.0,
    r_offset_mm: float = 0.0,
    theta_sign: float = 1.0,
    theta_offset_deg: float = 0.0,
    depth_column: str | None = None,
    object_name: str = "unknown",
) -> Path:
    """Write ``folder`` as a touchlab dataset (1 frame per tap, grey, resized to ``image_size`` (H, W)).

    r_mm = r_sign·row[r_column] + r_offset_mm and likewise θ; returns ``out_path``.
    """
    folder, out_path = Path(folder), Path(out_path)
    rows = _read_targets(folder, [c for c in (r_column, theta_column, depth_column) if c])
    height, width = (int(s) for s in image_size)
    attrs = {
        "source": f"bristol:{folder.resolve()}",
        "object": object_name,
        "config": {"r_column": r_column, "theta_column": theta_column, "r_sign": r_sign, "r_offset_mm": r_offset_mm,
                   "theta_sign": theta_sign, "theta_offset_deg": theta_offset_deg, "depth_column": depth_column,
                   "image_size": [height, width]},
    }
    with DatasetWriter(out_path, (height, width), 1, len(rows), attrs) as writer:
        for k in range(writer.n_complete, len(rows)):
            row = rows[k]
            image = _load_image(folder / "images" / row["sensor_image"], (height, width))
            writer.write_tap(image[None], {
                "r_mm": r_sign * _number(row, r_column) + r_offset_mm,
                "theta_deg": theta_sign * _number(row, theta_column) + theta_offset_deg,
                "roll_deg": 0.0,
                "pitch_deg": 0.0,
                "depth_mm": _number(row, depth_column) if depth_column else 0.0,
                "contour_index": -1,
                "object": object_name,
            })
    return out_path


def _read_targets(folder: Path, columns: list[str]) -> list[dict[str, str]]:
    csv_path = folder / "targets.csv"
    if not (folder / "images").is_dir():
        raise TouchlabError(f"Bristol folder {folder} has no images/ folder; point it at the folder holding images/ and targets.csv")
    if not csv_path.is_file():
        raise TouchlabError(f"Bristol folder {folder} has no targets.csv; it must list sensor_image and pose_1 … pose_6")
    with open(csv_path, newline="") as fh:
        reader = csv.DictReader(fh)
        header = [h.strip() for h in reader.fieldnames or []]
        rows = [{k.strip(): (v or "").strip() for k, v in row.items() if k} for row in reader]
    missing = [c for c in ["sensor_image", *columns] if c not in header]
    if missing:
        raise TouchlabError(f"{csv_path} lacks column(s) {', '.join(missing)}; its columns are: {', '.join(header)}")
    if not rows:
        raise TouchlabError(f"{csv_path} lists no images")
    absent = [row["sensor_image"] for row in rows if not (folder / "images" / row["sensor_image"]).is_file()]
    if absent:
        shown = ", ".join(absent[:5]) + (f" and {len(absent) - 5} more" if len(absent) > 5 else "")
        raise TouchlabError(f"{csv_path} names image file(s) missing from {folder / 'images'}: {shown}")
    return rows


def _load_image(path: Path, size: tuple[int, int]) -> np.ndarray:
    image = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if image is None:
        raise TouchlabError(f"image {path} cannot be read (corrupt or not an image)")
    if image.shape != size:
        shrinking = image.shape[0] > size[0] or image.shape[1] > size[1]
        image = cv2.resize(image, (size[1], size[0]), interpolation=cv2.INTER_AREA if shrinking else cv2.INTER_LINEAR)
    return image


def _number(row: dict[str, str], column: str) -> float:
    try:
        return float(row[column])
    except ValueError:
        raise TouchlabError(f"targets.csv: {column}={row[column]!r} for {row['sensor_image']} is not a number") from None
