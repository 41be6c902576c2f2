"""Writing output files atomically (a temporary sibling renamed onto the target only once complete)
and locking them against a second writer (a lock on a sibling file, never the file itself).

A job killed mid-write (SIGKILL, a full disk, an exception) leaves the previous file, or none,
never a truncated one that a later read or report would take as real.
"""
from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

from touchlab.errors import TouchlabError


def temporary_sibling(path: Path) -> Path:
    """A hidden name next to ``path``, unique per process (parallel writers never share one)."""
    return path.with_name(f".{path.name}.{os.getpid()}.tmp")


@contextmanager
def atomic_open(path: str | Path, mode: str = "w", **kwargs: Any) -> Iterator[IO[Any]]:
    """``open`` for writing whose file appears at ``path`` only if the block finishes without error."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temporary_sibling(path)
    try:
        with open(tmp, mode, **kwargs) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically; returns the path."""
    with atomic_open(path, "w", encoding="utf-8") as fh:
        fh.write(text)
    return Path(path)


def save_figure(fig: Any, path: str | Path, **kwargs: Any) -> Path:
    """``fig.savefig`` to ``path`` atomically, the format taken from the suffix."""
    path = Path(path)
    with atomic_open(path, "wb") as fh:
        fig.savefig(fh, format=path.suffix.lstrip(".") or "png", **kwargs)
    return path


def lock_file_of(path: Path) -> Path:
    """The hidden sibling ``.NAME.lock`` that locks ``path``: ``filelock`` owns its lock file (old
    releases truncate it on open, its Windows backend deletes it on release), so it is never ``path``."""
    return path.with_name(f".{path.name}.lock")


class ExclusiveLock:
    """An exclusive lock on ``path`` (a file or folder) held by one process at a time (``filelock``), taken
    on its sibling :func:`lock_file_of`, which is never deleted, so ``path`` itself is never touched.

    The operating system drops it when the holder exits, however it dies (``flock`` on Linux and
    macOS, ``msvcrt`` locking on Windows), so a killed job never leaves a stale lock. A second taker
    gets ``busy`` as a TouchlabError at once instead of waiting.
    """

    def __init__(self, path: str | Path, busy: str) -> None:
        self.path, self.busy = Path(path), busy
        self.lock_file = lock_file_of(self.path)
        self._lock: Any = None

    def acquire(self) -> "ExclusiveLock":
        from filelock import FileLock, Timeout

        from touchlab.errors import TouchlabError

        self.lock_file.parent.mkdir(parents=True, exist_ok=True)
        lock = FileLock(self.lock_file, timeout=0)
        try:
            lock.acquire()
        except Timeout:
            raise TouchlabError(self.busy) from None
        self._lock = lock
        return self

    def release(self) -> None:
        if self._lock is not None:
            self._lock.release()
            self._lock = None

    def __enter__(self) -> "ExclusiveLock":
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()


MLFLOW_URI_PREFIXES = ("runs:/", "models:/", "mlflow-artifacts:/")


def local_file(location: str, key: str, fix: str, uri_prefixes: tuple[str, ...] = MLFLOW_URI_PREFIXES) -> Path:
    """``location`` as a local file: an MLflow URI (one of ``uri_prefixes``) downloaded, else the path, which must
    be a file; otherwise an error naming ``key``, the location and ``fix`` (what to give instead)."""
    if location.startswith(uri_prefixes):
        import mlflow

        return Path(mlflow.artifacts.download_artifacts(location))
    path = Path(location).expanduser()
    if not path.is_file():
        raise TouchlabError(f"{key}={location} does not exist; {fix}")
    return path
