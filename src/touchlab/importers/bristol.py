"""Import the Bristol tactile tools' dataset layouts: an image folder plus ``targets.csv``.

The folder holds ``images/`` (camera images, processed as ``sensor_image_params.json`` says) or
``processed_images/`` (already cropped, thresholded and masked, as ``processed_image_params.json``
or ``process_image_params.json`` records), and ``targets.csv``: an image column (``sensor_image``)
and per-tap columns. ``pose_1 … pose_6`` are renamed ``pose_x … pose_Rz``; every numeric column
is kept by name as a float64 label (``pose_*``, ``shear_*``, ``object_*``, ...), and a text column
(``object_label``) becomes the ``object`` label. Images are read, preprocessed and written one at a
time into a hidden partial file renamed to the dataset once every tap is in.
"""
from __future__ import annotations

import csv
import json
import math
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import h5py
import numpy as np
from tqdm import tqdm

from touchlab.dataset import LABEL_COLUMNS, DatasetWriter, dataset_lock
from touchlab.errors import TouchlabError
from touchlab.sensor.preprocess import Preprocess
from touchlab.task import Task, check_target_values

POSE_COMPONENTS = ("pose_x", "pose_y", "pose_z", "pose_Rx", "pose_Ry", "pose_Rz")
POSE_RENAMES = {f"pose_{i}": name for i, name in enumerate(POSE_COMPONENTS, 1)}
IMAGE_DIRS = ("images", "processed_images")
PARAMS_FILES = ("sensor_image_params.json", "processed_image_params.json", "process_image_params.json")
PREPROCESS_KEYS = ("bbox", "thresh", "circle_mask_radius")
NUMERIC_PREFIXES = ("pose_", "shear_")  # columns that must be numbers (never read as text)
TEXT_COLUMN = "object"


@dataclass
class BristolLayout:
    """What an import folder holds, checked before any image is read or any file written.

    ``labels``: output column -> float64 values per row; ``objects``: the text label per row;
    ``params``: the Bristol keys from the dataset's own parameter file (``params_file``), which
    describe what was already done to the images when ``params_done``.
    """

    folder: Path
    image_dir: Path
    csv_path: Path
    images: list[str]
    labels: dict[str, np.ndarray]
    sources: dict[str, str]
    objects: list[str]
    text_source: str | None
    dropped: list[str] = field(default_factory=list)
    params: dict[str, Any] = field(default_factory=dict)
    params_file: Path | None = None
    params_done: bool = False


@dataclass
class ImportSummary:
    """What :func:`import_bristol` wrote."""

    path: Path
    taps: int
    columns: list[str]
    image_size: tuple[int, int]
    source_sizes: list[tuple[int, int]]
    preprocessing: str
    seconds: float
    resumed_at: int = 0

    @property
    def images_per_s(self) -> float:
        done = self.taps - self.resumed_at
        return done / self.seconds if self.seconds > 0 else float("nan")


def read_layout(folder: str | Path, image_dir: str | None = None, image_column: str = "sensor_image",
                task: Task | None = None, object_name: str = "unknown") -> BristolLayout:
    """Find the image folder, parse ``targets.csv`` and check every label and image file exists, and that the
    labels hold ``task``'s targets (when given) in a form a model can learn (:func:`check_target_values`)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise TouchlabError(f"folder={folder} is not a folder; point it at the folder holding "
                            "images/ (or processed_images/) and targets.csv")
    images_path = _image_dir(folder, image_dir)
    csv_path = folder / "targets.csv"
    if not csv_path.is_file():
        raise TouchlabError(f"folder {folder} has no targets.csv; it must list the images ({image_column}) "
                            "and their labels (pose_x … pose_Rz or pose_1 … pose_6)")
    with open(csv_path, newline="") as fh:
        reader = csv.reader(fh)
        header = [h.strip() for h in next(reader, [])]
        rows = [[v.strip() for v in row] for row in reader if any(v.strip() for v in row)]
    if image_column not in header:
        raise TouchlabError(f"{csv_path} has no image column {image_column!r}; its columns are: "
                            f"{', '.join(header)}; set image_column= to the one naming the image files")
    if not rows:
        raise TouchlabError(f"{csv_path} lists no images")
    for k, row in enumerate(rows):
        if len(row) != len(header):
            raise TouchlabError(f"{csv_path} row {k + 1} has {len(row)} values for {len(header)} columns; "
                                "fix or drop that row")
    image_index = header.index(image_column)
    images = [row[image_index] for row in rows]
    labels, sources, texts = _columns(csv_path, header, rows, images, image_column)
    if task is not None:
        _check_task_columns(task, labels, csv_path)
    text_source = next((c for c in ("object_label", TEXT_COLUMN) if c in texts), next(iter(texts), None))
    objects = texts[text_source] if text_source else [object_name] * len(rows)
    absent = [name for name in images if not (images_path / name).is_file()]
    if absent:
        shown = ", ".join(absent[:5]) + (f" and {len(absent) - 5} more" if len(absent) > 5 else "")
        raise TouchlabError(f"{csv_path} names image file(s) missing from {images_path}: {shown}; "
                            "restore them or drop their rows")
    layout = BristolLayout(folder, images_path, csv_path, images, labels, sources, objects, text_source,
                           [c for c in texts if c != text_source])
    raw = not images_path.name.startswith("processed")
    for name in PARAMS_FILES[:1] if raw else PARAMS_FILES[1:]:
        if (folder / name).is_file():
            layout.params_file, layout.params, layout.params_done = folder / name, _read_params(folder / name), not raw
            break
    return layout


def import_bristol(folder: str | Path, out_path: str | Path, image_size: Sequence[int] = (128, 128),
                   image_dir: str | None = None, image_column: str = "sensor_image",
                   preprocess: Mapping[str, Any] | None = None, task: Task | None = None,
                   object_name: str = "unknown",
                   progress: bool = True) -> ImportSummary:
    """Write ``folder`` as a touchlab dataset at ``out_path`` (1 frame per tap, grey, ``image_size`` (H, W)).

    ``preprocess`` overrides the dataset's own ``bbox`` / ``thresh`` / ``circle_mask_radius``
    (false turns one off) and is applied to every image. A bad folder, column, label or image is a
    TouchlabError and leaves no file; an interrupted import leaves a hidden partial file that the
    same import resumes.
    """
    out_path = Path(out_path)
    size = tuple(int(s) for s in image_size)
    if out_path.exists():
        raise TouchlabError(f"dataset {out_path} already exists; delete it or import under another dataset= name")
    layout = read_layout(folder, image_dir, image_column, task, object_name)
    overrides = {k: v for k, v in (preprocess or {}).items() if v is not None}
    unknown = sorted(set(overrides) - set(PREPROCESS_KEYS))
    if unknown:
        raise TouchlabError(f"preprocess keys {', '.join(unknown)} are not known; use {', '.join(PREPROCESS_KEYS)}")
    plan = _Plan(size, layout, overrides)
    columns = {name: np.float64 for name in layout.labels} | {TEXT_COLUMN: LABEL_COLUMNS["object"]}
    config = {
        "folder": str(layout.folder.resolve()), "image_dir": layout.image_dir.name, "image_column": image_column,
        "image_size": list(size), "preprocess": dict(overrides), "dataset_params": layout.params,
        "params_file": layout.params_file.name if layout.params_file else None, "columns": list(columns),
        "sources": layout.sources, "taps": len(layout.images), "object_name": object_name,
    }
    config_json = json.dumps(config, sort_keys=True)
    attrs = {"source": f"bristol:{layout.folder.resolve()}", "object": layout.objects[0], "import_config": config_json,
             "config": config}
    rest = layout.image_dir / REFERENCE_IMAGE
    if rest.is_file() and REFERENCE_IMAGE not in layout.images:
        attrs["reference_image"] = plan.read(rest, "the untouched reference image")
    partial = out_path.with_name(f".{out_path.stem}.partial{out_path.suffix}")
    _discard_stale(partial, out_path, config_json)
    writer = DatasetWriter(partial, size, 1, len(layout.images), attrs, label_columns=columns, lock_path=out_path)
    start = writer.n_complete
    began = time.perf_counter()
    try:
        with writer:
            bar = tqdm(range(start, len(layout.images)), desc="import", unit="image", initial=start,
                       total=len(layout.images), disable=not progress)
            for k in bar:
                image = plan(k)
                labels = {name: values[k] for name, values in layout.labels.items()}
                labels[TEXT_COLUMN] = layout.objects[k]
                writer.write_tap(image[None], labels)
        os.replace(partial, out_path)
    except KeyboardInterrupt:
        raise  # the partial file stays: the same import resumes at the first missing tap
    except BaseException:
        writer.close()
        partial.unlink(missing_ok=True)
        raise
    return ImportSummary(out_path, len(layout.images), list(columns), size, sorted(plan.source_sizes),
                         plan.describe(), time.perf_counter() - began, start)


#: The Bristol collection scripts' first image: the sensor at rest, before any tap (no row of its own).
REFERENCE_IMAGE = "image_0.png"


class _Plan:
    """Reads image ``k`` and brings it to ``size``: the config's preprocessing on every image, the
    dataset's own raw-image parameters where an image does not show them done already (cropped to
    the bbox's size, or binary), the parameters of processed images never again."""

    def __init__(self, size: tuple[int, int], layout: BristolLayout, overrides: Mapping[str, Any]) -> None:
        self.size, self.layout, self.overrides = size, layout, dict(overrides)
        self.pending = {} if layout.params_done else {k: layout.params[k] for k in PREPROCESS_KEYS
                                                      if layout.params.get(k) not in (None, False)
                                                      and k not in overrides}
        self.source_sizes: set[tuple[int, int]] = set()
        self.applied: dict[str, int] = {}
        self._cache: dict[tuple[str, ...], Preprocess] = {}

    def __call__(self, k: int) -> np.ndarray:
        return self.read(self.layout.image_dir / self.layout.images[k], f"row {k + 1}")

    def read(self, path: Path, where: str) -> np.ndarray:
        """The image at ``path`` brought to ``size`` (``where`` names it in errors: its csv row)."""
        image = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        if image is None or image.size == 0:
            raise TouchlabError(f"image {path} ({where} of {self.layout.csv_path.name}) cannot be read "
                                "(corrupt or not an image); replace it or drop its row")
        self.source_sizes.add(image.shape[:2])
        keys = tuple(k for k in PREPROCESS_KEYS if k in self.pending and self._needed(k, image))
        for key in keys:
            self.applied[key] = self.applied.get(key, 0) + 1
        steps = self._cache.get(keys)
        if steps is None:
            params = {k: v for k, v in self.overrides.items() if v is not False} | {k: self.pending[k] for k in keys}
            steps = self._cache[keys] = Preprocess.from_bristol(self.size, params)
        try:
            return steps(image)
        except TouchlabError as exc:
            raise TouchlabError(f"image {path} ({where}): {exc}; fix preprocess.bbox or the dataset's "
                                f"{self.layout.params_file.name if self.layout.params_file else 'parameters'}") from None

    def _needed(self, key: str, image: np.ndarray) -> bool:
        if key == "bbox":
            x0, y0, x1, y1 = (int(v) for v in self.pending["bbox"])
            return image.shape[:2] != (y1 - y0, x1 - x0)
        if key == "thresh":
            return bool(((image != 0) & (image != 255)).any())
        return True

    def describe(self) -> str:
        parts = [f"{k}={v} (config)" for k, v in self.overrides.items()]
        if self.layout.params_file and self.layout.params_done:
            parts.append(f"{self.layout.params_file.name} records processing already done: not repeated")
        parts += [f"{k}={self.pending[k]} ({self.layout.params_file.name}, on {self.applied.get(k, 0)} images)"
                  for k in self.pending]
        return "; ".join(parts + [f"resized to {self.size[0]}x{self.size[1]}"])


def _check_task_columns(task: Task, labels: Mapping[str, np.ndarray], csv_path: Path) -> None:
    """The task's target columns are among the labels, vary, and an angle over ±180° wraps."""
    missing = [k for k, column in enumerate(task.columns) if column not in labels]
    if missing:
        raise TouchlabError(f"{task.describe()} reads label columns {', '.join(task.columns)}; {csv_path} lacks "
                            f"{', '.join(task.columns[k] for k in missing)} (its numeric columns, pose_1 … pose_6 read "
                            f"as pose_x … pose_Rz: {', '.join(labels) or 'none'}); pass the task this data is for "
                            f"(task=NAME) or map the target to a column with task.targets.{missing[0]}.column=COLUMN")
    check_target_values(task, np.stack([labels[c] for c in task.columns], axis=1), str(csv_path), labels)


def _image_dir(folder: Path, image_dir: str | None) -> Path:
    if image_dir:
        path = folder / image_dir
        if not path.is_dir():
            raise TouchlabError(f"image_dir={image_dir!r}: {folder} has no such folder; its folders: "
                                f"{', '.join(sorted(p.name for p in folder.iterdir() if p.is_dir())) or 'none'}")
        return path
    found = [name for name in IMAGE_DIRS if (folder / name).is_dir()]
    if not found:
        raise TouchlabError(f"folder {folder} has no images/ or processed_images/ folder; point folder= at the "
                            "folder holding one of them and targets.csv, or name the image folder with image_dir=")
    if len(found) > 1:
        raise TouchlabError(f"folder {folder} holds both images/ and processed_images/; choose one with "
                            "image_dir=images or image_dir=processed_images")
    return folder / found[0]


def _columns(csv_path: Path, header: list[str], rows: list[list[str]], images: list[str],
             image_column: str) -> tuple[dict[str, np.ndarray], dict[str, str], dict[str, list[str]]]:
    """Numeric columns (renamed, float64) and text columns of the csv; a mixed column is an error."""
    labels: dict[str, np.ndarray] = {}
    sources: dict[str, str] = {}
    texts: dict[str, list[str]] = {}
    for j, column in enumerate(header):
        if column == image_column or not column:
            continue
        name = POSE_RENAMES.get(column, column)
        if name in sources or (name in header and name != column):
            raise TouchlabError(f"{csv_path} has both {column} and {name}, which name the same label; drop one")
        if "/" in name:
            raise TouchlabError(f"{csv_path} column {column!r}: a label name cannot contain '/'; rename it")
        values = [row[j] for row in rows]
        numbers = [_float(v) for v in values]
        bad = [k for k, x in enumerate(numbers) if x is None]
        if not bad:
            if name == TEXT_COLUMN:
                raise TouchlabError(f"{csv_path} column {TEXT_COLUMN!r} holds numbers, but that name is the text "
                                    "label of the object; rename the column")
            labels[name] = np.asarray(numbers, dtype=np.float64)
            sources[name] = column
        elif len(bad) == len(values) and not name.startswith(NUMERIC_PREFIXES):
            texts[column] = values
        else:
            k = bad[0]
            raise TouchlabError(f"{csv_path} row {k + 1} ({images[k]}): {column}={values[k]!r} is not a number; "
                                "fix the value or drop the row")
    return labels, sources, texts


def _float(text: str) -> float | None:
    try:
        value = float(text)
    except ValueError:
        return None
    return value if math.isfinite(value) else None


def _read_params(path: Path) -> dict[str, Any]:
    try:
        params = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise TouchlabError(f"{path} is not readable JSON ({exc}); fix it, or move it away and give "
                            "preprocess.* in the config") from None
    if not isinstance(params, dict):
        raise TouchlabError(f"{path} must hold a JSON object of image parameters (bbox, thresh, circle_mask_radius)")
    return params


def _discard_stale(partial: Path, out_path: Path, config_json: str) -> None:
    """Delete a partial file left by an interrupted import of another folder or config; keep one of this import."""
    if not partial.exists():
        return
    with dataset_lock(out_path):
        same = False
        for swmr in (False, True):
            try:
                with h5py.File(partial, "r", libver="latest" if swmr else None, swmr=swmr, locking=False) as f:
                    same = str(f.attrs.get("import_config", "")) == config_json
                break
            except OSError:
                continue
        if not same:
            partial.unlink()
