"""Tactile datasets on disk: one HDF5 file of tap images and per-tap labels, written crash-safely.

Layout: ``images`` ``[taps, frames, H, W] uint8`` for a grey sensor, ``[taps, frames, H, W, C]`` for
one with C > 1 colour channels (channels last, as the sensor reads them; one tap per compressed
chunk, resizable along taps), a ``labels`` group of 1-D per-tap columns, a scalar ``n_complete`` dataset (taps whose images
and labels are both on disk), and file attributes (config and sensor YAML, seed, version, planned
taps). The writer uses HDF5 SWMR mode so a SIGKILLed collection leaves a readable file.
"""
from __future__ import annotations

import os
import zlib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import h5py
import numpy as np
from omegaconf import DictConfig, OmegaConf

import touchlab
from touchlab.convention import VERSION as CONVENTION_VERSION
from touchlab.convention import upgrade_labels
from touchlab.files import ExclusiveLock
from touchlab.errors import TouchlabError
from touchlab.task import Task, task_of

if TYPE_CHECKING:
    from touchlab.torch_dataset import FrameDataset

LABEL_COLUMNS: dict[str, Any] = {
    "r_mm": np.float64,
    "theta_deg": np.float64,
    "roll_deg": np.float64,
    "pitch_deg": np.float64,
    "depth_mm": np.float64,
    "contour_index": np.int64,
    "object": h5py.string_dtype("utf-8", 64),
}
# touchlab's simulated datasets store their pose under these names; they read as the Bristol pose components.
POSE_ALIASES: dict[str, str] = {
    "r_mm": "pose_x",
    "theta_deg": "pose_Rz",
    "depth_mm": "pose_z",
    "roll_deg": "pose_Rx",
    "pitch_deg": "pose_Ry",
}

_HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
# h5py's gzip level, which a dataset's image chunks are deflated with: the frames' pixel noise leaves little to
# find (level 1 stores 77.2 % of the bytes, level 4 76.4 %) and level 1 deflates a tap in 60 % of level 4's time
GZIP_LEVEL = 1


def compress_tap(images: np.ndarray) -> bytes:
    """One tap's images ``[frames, H, W(, C)]`` uint8 deflated as the dataset's gzip filter stores its chunk, so
    a worker process can compress while the writer only stores (:meth:`DatasetWriter.write_taps`'s ``chunks``)."""
    return zlib.compress(np.ascontiguousarray(images, dtype=np.uint8).tobytes(), GZIP_LEVEL)


class DatasetWriter:
    """Append taps to a dataset file, resuming where a killed collection stopped.

    A tap counts once its images and labels are flushed and ``n_complete`` has been bumped and
    flushed after them; rows at or beyond ``n_complete`` are overwritten on resume. ``label_columns``
    (name -> dtype, default :data:`LABEL_COLUMNS`) are the dataset's per-tap columns: every tap
    gives exactly these, the ``labels`` group records them in its ``columns`` attribute, and
    resuming with other columns is refused. ``image_shape`` is the sensor's ``frame_shape``:
    ``(H, W)`` for grey frames, ``(H, W, C)`` for C colour channels. The writer holds the lock of
    ``lock_path`` (default ``path``; a file built under a temporary name passes its final name) from
    before it looks at the file until it closes; ``overwrite`` deletes an existing file under that lock.
    """

    def __init__(
        self,
        path: str | Path,
        image_shape: Sequence[int],
        frames: int,
        planned_taps: int,
        attrs: Mapping[str, Any] | None = None,
        compression: str = "gzip",
        label_columns: Mapping[str, Any] | None = None,
        overwrite: bool = False,
        lock_path: str | Path | None = None,
    ) -> None:
        self.path = Path(path)
        self.tap_shape = (int(frames), *map(int, image_shape))
        self.label_columns = dict(LABEL_COLUMNS if label_columns is None else label_columns)
        if not self.label_columns:
            raise TouchlabError(f"dataset {self.path}: label_columns is empty; give at least one per-tap column")
        attrs = {"pose_convention": CONVENTION_VERSION} | {k: _attr_value(v) for k, v in (attrs or {}).items()}
        self._held: ExclusiveLock | None = dataset_lock(lock_path or self.path).acquire()
        try:
            if overwrite:
                self.path.unlink(missing_ok=True)
            if self.path.exists():
                _clear_write_flags(self.path)
                self._file = self._open_existing(attrs, planned_taps)
            else:
                self.path.parent.mkdir(parents=True, exist_ok=True)
                self._file = self._create(attrs, planned_taps, compression)
        except BaseException:
            self._release_lock()
            raise
        self._file.swmr_mode = True
        self.n_complete = int(self._file["n_complete"][()])

    def write_tap(self, images: np.ndarray, labels: Mapping[str, Any]) -> int:
        """Store one tap's frames ``[frames, H, W]`` (or ``[frames, H, W, C]``) uint8 and its labels; returns
        the tap's index."""
        return self.write_taps(np.asarray(images)[None], [labels])

    def write_taps(self, images: np.ndarray | None, labels: Sequence[Mapping[str, Any]],
                   chunks: Sequence[bytes] | None = None) -> int:
        """Store n taps at once (``images`` ``[n, frames, H, W(, C)]`` uint8, one label row each) with one flush
        pair, so they count together (a kill keeps all or none of them); returns the first one's index.
        ``chunks``: each tap's images already deflated by :func:`compress_tap` from arrays of the dataset's tap
        shape, stored as they are (the same images read back); then ``images`` may be None."""
        stored = self._file["images"]
        # any deflate stream inflates the same, so chunks of one gzip level go into a file made with another
        direct = chunks is not None and stored.compression == "gzip"
        if images is None and not direct:
            raise TouchlabError(f"dataset {self.path}: taps given only as deflated chunks need images stored with "
                                "gzip; pass the images themselves")
        if direct and len(chunks) != len(labels):
            raise TouchlabError(f"dataset {self.path}: {len(chunks)} deflated taps for {len(labels)} label rows")
        if images is not None:
            images = np.asarray(images)
            if images.shape[1:] != self.tap_shape or images.dtype != np.uint8 or len(images) != len(labels):
                raise TouchlabError(
                    f"tap images for {self.path} must be uint8 of shape {self.tap_shape}, one per label row, "
                    f"got {images.dtype} {images.shape[1:]} x {len(images)} for {len(labels)} rows"
                )
        for row in labels:
            missing = [c for c in self.label_columns if c not in row]
            extra = [c for c in row if c not in self.label_columns]
            if missing or extra:
                raise TouchlabError(
                    f"tap labels for {self.path} " + "; ".join(
                        ([f"lack {', '.join(missing)}"] if missing else [])
                        + ([f"have {', '.join(extra)}, which the dataset has no column for"] if extra else []))
                    + f" (its columns: {', '.join(self.label_columns)})"
                )
        k, n = self.n_complete, len(labels)
        columns = [self._file["images"], *(self._file["labels"][c] for c in self.label_columns)]
        if columns[0].shape[0] < k + n:
            for column in columns:
                column.resize(k + n, axis=0)
        if direct:
            corner = (0,) * len(self.tap_shape)
            for i, chunk in enumerate(chunks):
                stored.id.write_direct_chunk((k + i, *corner), chunk)
        else:
            stored[k:k + n] = images
        for name in self.label_columns:
            column = self._file["labels"][name]
            column[k:k + n] = np.array([row[name] for row in labels], dtype=column.dtype)
        self._file.flush()
        self._file["n_complete"][()] = k + n
        self._file.flush()
        self.n_complete = k + n
        return k

    def close(self) -> None:
        """Flush and close the file (the data are already safe after every tap)."""
        if self._file.id.valid:
            self._file.flush()
            self._file.close()
        self._release_lock()

    def __enter__(self) -> "DatasetWriter":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _create(self, attrs: dict[str, Any], planned_taps: int, compression: str) -> h5py.File:
        # Built under a temporary name and renamed once complete, so a kill here leaves no half file.
        partial = self.path.with_name(f".{self.path.name}.partial")
        f = h5py.File(partial, "w", libver="latest", locking=False)
        f.create_dataset(
            "images", shape=(0, *self.tap_shape), maxshape=(None, *self.tap_shape),
            chunks=(1, *self.tap_shape), dtype=np.uint8, compression=compression,
            compression_opts=GZIP_LEVEL if compression == "gzip" else None,
        )
        labels = f.create_group("labels")
        for name, dtype in self.label_columns.items():
            labels.create_dataset(name, shape=(0,), maxshape=(None,), chunks=(256,), dtype=dtype)
        labels.attrs["columns"] = list(self.label_columns)
        f.create_dataset("n_complete", shape=(), dtype=np.int64, data=0)
        f.attrs.update(attrs)
        f.attrs["touchlab_version"] = touchlab.__version__
        f.attrs["planned_taps"] = int(planned_taps)
        f.flush()
        os.replace(partial, self.path)
        return f

    def _open_existing(self, attrs: dict[str, Any], planned_taps: int) -> h5py.File:
        try:
            f = h5py.File(self.path, "r+", libver="latest", locking=False)
        except OSError as exc:
            raise TouchlabError(
                f"cannot resume {self.path}: it is not a readable touchlab dataset ({exc}); "
                "pick a new path or delete the file"
            ) from None
        found = tuple(f["images"].shape[1:]) if "images" in f else None
        problems = []
        if found != self.tap_shape:
            problems.append(f"frames×H×W(×C) {found} (wanted {self.tap_shape})")
        if "n_complete" not in f or "labels" not in f:
            problems.append("no n_complete/labels")
        else:
            stored = {name: f["labels"][name].dtype for name in f["labels"]}
            wanted = {name: np.dtype(dtype) for name, dtype in self.label_columns.items()}
            if set(stored) != set(wanted) or any(stored[n].kind != wanted[n].kind for n in wanted):
                problems.append(f"label columns {', '.join(sorted(stored))} "
                                f"(wanted {', '.join(sorted(wanted))})")
        if "pose_convention" in attrs and "pose_convention" not in f.attrs:
            problems.append("labels in the pose convention before touchlab.convention's (resuming would mix two)")
        for key in ("object", "seed", "task", "pose_convention"):
            if key in attrs and key in f.attrs and f.attrs[key] != attrs[key]:
                stored = f.attrs[key].item() if hasattr(f.attrs[key], "item") else f.attrs[key]
                problems.append(f"{key}={stored!r} (wanted {attrs[key]!r})")
        if "sensor" in attrs and "sensor" in f.attrs:
            changed = _changed_keys(str(f.attrs["sensor"]), str(attrs["sensor"]))
            if changed:
                problems.append(f"another sensor config (differs in {', '.join(changed)}), so resuming would mix "
                                "two sensors in one dataset")
        if problems:
            f.close()
            raise TouchlabError(
                f"dataset {self.path} already exists with {'; '.join(problems)}; "
                "pick a new path or delete the file to start over"
            )
        f.attrs["planned_taps"] = int(planned_taps)
        return f

    def _release_lock(self) -> None:
        if self._held is not None:
            self._held.release()
            self._held = None


def dataset_lock(path: str | Path) -> ExclusiveLock:
    """The lock every writer of the dataset file ``path`` holds (on its sibling ``.NAME.lock``)."""
    return ExclusiveLock(path, f"dataset {path} is being written by another process; wait for it or use a new path")


def complete_taps(path: str | Path) -> int:
    """How many complete taps the dataset file ``path`` holds (its ``n_complete``), read without a lock."""
    with _open_read(Path(path)) as file:
        if "n_complete" not in file:
            raise TouchlabError(f"dataset file {path} has no 'n_complete' count; it is not a touchlab dataset")
        return int(file["n_complete"][()])


def file_attrs(path: str | Path) -> dict[str, Any]:
    """The file attributes (config YAML, seed, task, ...) of the dataset file ``path``, read without a lock,
    whether or not it holds a complete tap yet."""
    with _open_read(Path(path)) as file:
        return {k: _plain(v) for k, v in file.attrs.items()}


class _TapView:
    """The complete taps of the ``images`` dataset, read lazily: ``view[i]`` is ``[frames, H, W]``."""

    def __init__(self, dataset: h5py.Dataset, n: int) -> None:
        self._dataset, self._n = dataset, n
        self.shape = (n, *dataset.shape[1:])
        self.dtype = dataset.dtype

    def __len__(self) -> int:
        return self._n

    def __getitem__(self, index: Any) -> np.ndarray:
        first, rest = (index[0], index[1:]) if isinstance(index, tuple) else (index, ())
        taps = np.arange(self._n)[first]
        if taps.ndim == 0:
            return self._dataset[(int(taps), *rest)]
        if taps.size == 0:
            return np.empty((0, *self.shape[1:]), self.dtype)[(slice(None), *rest)]
        unique, inverse = np.unique(taps, return_inverse=True)
        if unique[-1] - unique[0] + 1 == unique.size:
            block = self._dataset[(slice(int(unique[0]), int(unique[-1]) + 1), *rest)]
        else:
            block = self._dataset[(unique, *rest)]
        return block[inverse]


class TactileDataset:
    """A read-only dataset file: lazy ``images``, per-tap ``labels``, file ``attrs``; ``len`` is taps."""

    def __init__(self, path: Path, file: h5py.File) -> None:
        self.path = path
        self._file = file
        n = int(file["n_complete"][()])
        self.images = _TapView(file["images"], n)
        self.labels: dict[str, np.ndarray] = {}
        for name in file["labels"]:
            column = file["labels"][name][:n]
            self.labels[name] = column.astype(str) if column.dtype.kind in "SO" else column
        self.attrs: dict[str, Any] = {k: _plain(v) for k, v in file.attrs.items()}
        self.labels = upgrade_labels(self.labels, self.attrs)

    def __len__(self) -> int:
        return len(self.images)

    @property
    def frames(self) -> int:
        """Frames stored per tap."""
        return int(self.images.shape[1])

    @property
    def image_shape(self) -> tuple[int, int]:
        """(height, width) of every frame."""
        return tuple(self.images.shape[2:4])

    @property
    def channels(self) -> int:
        """Colour channels of every frame: 1 for ``[taps, frames, H, W]``, C for ``[taps, frames, H, W, C]``."""
        return 1 if len(self.images.shape) == 4 else int(self.images.shape[4])

    def column(self, name: str) -> np.ndarray:
        """The per-tap label column ``name``, under its own name or its alias (``pose_x`` ↔ ``r_mm``, ...)."""
        return label_column(self.labels, name, str(self.path))

    def targets(self, task: Task | None = None) -> np.ndarray:
        """Per-tap targets of ``task`` (default edge_2d: r_mm, theta_deg), ``[taps, targets]`` float64."""
        task = task_of(task)
        missing = [c for c in task.columns if _resolve(self.labels, c) is None]
        if missing:
            raise TouchlabError(
                f"dataset {self.path} has no column {', '.join(missing)} for {task.describe()}; its label "
                f"columns are: {', '.join(sorted(self.labels))}. Collect or import it with the task's components, "
                "or choose a task whose targets it has"
            )
        return np.stack([np.asarray(self.column(c), dtype=np.float64) for c in task.columns], axis=1)

    def first_taps(self, taps: int | None) -> range:
        """The indices of its first ``taps`` taps (all of them for None); more than it holds is refused with the fix."""
        if taps is None:
            return range(len(self))
        if int(taps) > len(self):
            raise TouchlabError(f"taps={taps}: {self.path} holds {len(self)} taps; pass taps={len(self)} or fewer, "
                                "or taps=null")
        return range(int(taps))

    def load_images(self, taps: Sequence[int] | None = None) -> np.ndarray:
        """The images of ``taps`` (all by default) in memory, ``[taps, frames, H, W(, C)] uint8``."""
        return self.images[slice(None) if taps is None else np.asarray(taps, dtype=np.int64)]

    def frame_dataset(self, taps: Sequence[int] | None = None, frames: Sequence[int] | None = None,
                      task: Task | None = None) -> "FrameDataset":
        """A torch Dataset of every chosen frame of ``taps``: (image ``[C, H, W]`` float 0..1, the task's
        targets ``[targets]``; edge_2d by default)."""
        from touchlab.torch_dataset import FrameDataset  # torch only once a training set is built

        taps = np.arange(len(self)) if taps is None else np.asarray(taps, dtype=np.int64)
        if taps.size == 0:
            raise TouchlabError(f"no taps chosen from {self.path} to build a training set; choose at least one")
        if taps.min() < 0 or taps.max() >= len(self):
            raise TouchlabError(f"tap indices must lie in 0..{len(self) - 1} for {self.path}, got {taps.min()}..{taps.max()}")
        images = self.load_images(taps)
        if frames is not None:
            images = images[:, np.asarray(frames, dtype=np.int64)]
        n_frames = images.shape[1]
        targets = np.repeat(self.targets(task)[taps], n_frames, axis=0)
        return FrameDataset(images.reshape(-1, *images.shape[2:]), targets, np.repeat(taps, n_frames))

    def close(self) -> None:
        """Close the file."""
        self._file.close()

    def __enter__(self) -> "TactileDataset":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _aliases(name: str) -> list[str]:
    """The other names of a pose column (:data:`POSE_ALIASES`, either way round)."""
    return [legacy for legacy, pose in POSE_ALIASES.items() if pose == name] + \
        ([POSE_ALIASES[name]] if name in POSE_ALIASES else [])


def _resolve(labels: Mapping[str, np.ndarray], name: str) -> str | None:
    return next((n for n in (name, *_aliases(name)) if n in labels), None)


def label_column(labels: Mapping[str, np.ndarray], name: str, where: str = "the dataset") -> np.ndarray:
    """``labels[name]``, else the column ``name`` is an alias of (:data:`POSE_ALIASES`, either way round);
    a missing column is one TouchlabError naming it and the columns present."""
    found = _resolve(labels, name)
    if found is None:
        also = f" (or its alias {', '.join(_aliases(name))})" if _aliases(name) else ""
        raise TouchlabError(f"{where} has no label column {name}{also}; its columns are: {', '.join(sorted(labels))}")
    return labels[found]


def open_dataset(path: str | Path) -> TactileDataset:
    """Open and validate a dataset file read-only; a missing, corrupt or incomplete file raises TouchlabError."""
    path = Path(path)
    if not path.is_file():
        raise TouchlabError(f"dataset file {path} does not exist; run `touchlab collect` or check the path")
    with open(path, "rb") as fh:
        if fh.read(8) != _HDF5_SIGNATURE:
            raise TouchlabError(f"dataset file {path} is not an HDF5 file (corrupt or wrong file); re-collect it")
    file = _open_read(path)
    try:
        _validate(path, file)
        return TactileDataset(path, file)
    except TouchlabError:
        file.close()
        raise
    except (OSError, KeyError, ValueError) as exc:
        file.close()
        raise TouchlabError(f"dataset file {path} is damaged ({exc}); re-collect it") from None


def _open_read(path: Path) -> h5py.File:
    errors = []
    for swmr in (False, True):
        try:
            return h5py.File(path, "r", libver="latest" if swmr else None, swmr=swmr, locking=False)
        except OSError as exc:
            errors.append(str(exc))
    raise TouchlabError(f"dataset file {path} cannot be read as HDF5 (corrupt or truncated: {errors[0]}); re-collect it")


def _validate(path: Path, file: h5py.File) -> None:
    if "images" not in file:
        raise TouchlabError(f"dataset file {path} has no 'images' dataset; it is not a touchlab dataset")
    images = file["images"]
    if images.ndim not in (4, 5) or images.dtype != np.uint8:
        raise TouchlabError(
            f"dataset file {path}: 'images' must be uint8 [taps, frames, H, W] or [taps, frames, H, W, C], "
            f"got {images.dtype} {images.shape}"
        )
    if "labels" not in file or not isinstance(file["labels"], h5py.Group):
        raise TouchlabError(f"dataset file {path} has no 'labels' group; it is not a touchlab dataset")
    if not len(file["labels"]):
        raise TouchlabError(f"dataset file {path} has no label columns; it is not a touchlab dataset")
    if "n_complete" not in file:
        raise TouchlabError(f"dataset file {path} has no 'n_complete' count; it is not a touchlab dataset")
    n = int(file["n_complete"][()])
    if n <= 0:
        raise TouchlabError(f"dataset file {path} has no complete taps; collect some before using it")
    short = [c for c in file["labels"] if file["labels"][c].shape[0] < n]
    if images.shape[0] < n or short:
        raise TouchlabError(
            f"dataset file {path} claims {n} taps but images has {images.shape[0]} and labels "
            f"{', '.join(short) or 'are complete'}; the file is damaged, re-collect it"
        )
    end = _end_of_file_address(path)
    if end is not None and os.path.getsize(path) < end:  # HDF5 can hang, not fail, reading past the end
        raise TouchlabError(f"dataset file {path} is truncated ({os.path.getsize(path)} of its {end} bytes); "
                            "re-collect it")
    images[n - 1, 0]  # decompress the last tap: a truncated file fails here rather than mid-training


def _end_of_file_address(path: Path) -> int | None:
    """The file length a version 2/3 HDF5 superblock records (None for older superblocks)."""
    with open(path, "rb") as fh:
        head = fh.read(48)
    if len(head) < 12 or head[:8] != _HDF5_SIGNATURE or head[8] < 2:
        return None
    offsets = head[9]
    start = 12 + 2 * offsets
    if len(head) < start + offsets:
        return None
    return int.from_bytes(head[start:start + offsets], "little")


def _attr_value(value: Any) -> Any:
    if isinstance(value, DictConfig):
        return OmegaConf.to_yaml(value, resolve=True)
    if isinstance(value, Mapping):
        return OmegaConf.to_yaml(OmegaConf.create(dict(value)))
    return value


def _plain(value: Any) -> Any:
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.generic):
        return value.item()
    return value


def _clear_write_flags(path: Path) -> None:
    """Clear the superblock's "open for writing" flags a killed writer left (what ``h5clear -s`` does)."""
    with open(path, "r+b") as fh:
        head = fh.read(12)
        if len(head) < 12 or head[:8] != _HDF5_SIGNATURE or head[8] < 2 or head[11] == 0:
            return
        size = 12 + 4 * head[9]
        fh.seek(0)
        block = bytearray(fh.read(size + 4))
        if len(block) < size + 4 or int.from_bytes(block[size:], "little") != _lookup3(bytes(block[:size])):
            return
        block[11] = 0
        block[size:] = _lookup3(bytes(block[:size])).to_bytes(4, "little")
        fh.seek(0)
        fh.write(block)


_M32 = 0xFFFFFFFF


def _rot(x: int, k: int) -> int:
    return ((x << k) | (x >> (32 - k))) & _M32


def _lookup3(data: bytes) -> int:
    """Bob Jenkins' lookup3 ``hashlittle`` with seed 0: HDF5's metadata checksum."""
    n = len(data)
    a = b = c = (0xDEADBEEF + n) & _M32
    word = lambda i, m: int.from_bytes(data[i:i + m], "little")  # noqa: E731
    i = 0
    while n > 12:
        a, b, c = (a + word(i, 4)) & _M32, (b + word(i + 4, 4)) & _M32, (c + word(i + 8, 4)) & _M32
        for x, y, z, k in ((0, 2, 1, 4), (1, 0, 2, 6), (2, 1, 0, 8), (0, 2, 1, 16), (1, 0, 2, 19), (2, 1, 0, 4)):
            v = [a, b, c]
            v[x] = ((v[x] - v[y]) & _M32) ^ _rot(v[y], k)
            v[y] = (v[y] + v[z]) & _M32
            a, b, c = v
        n -= 12
        i += 12
    if n == 0:
        return c
    a = (a + word(i, min(n, 4))) & _M32
    b = (b + word(i + 4, max(0, min(n - 4, 4)))) & _M32 if n > 4 else b
    c = (c + word(i + 8, n - 8)) & _M32 if n > 8 else c
    for x, y, k in ((2, 1, 14), (0, 2, 11), (1, 0, 25), (2, 1, 16), (0, 2, 4), (1, 0, 14), (2, 1, 24)):
        v = [a, b, c]
        v[x] = ((v[x] ^ v[y]) - _rot(v[y], k)) & _M32
        a, b, c = v
    return c


def _changed_keys(stored: str, wanted: str) -> list[str]:
    """Top-level keys whose values differ between two YAML sensor configs."""
    a = OmegaConf.to_container(OmegaConf.create(stored)) or {}
    b = OmegaConf.to_container(OmegaConf.create(wanted)) or {}
    return sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
