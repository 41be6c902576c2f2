"""SIGTERM as a reliable Ctrl-C: the job unwinds, its MLflow run ends KILLED, its data are kept.

A KeyboardInterrupt raised from a signal handler can land inside a finaliser (an h5py object
being freed, say), where Python prints and drops it and the job runs on. So the first SIGTERM also
starts a thread that repeats the signal every few seconds until the interrupt is acknowledged by
the code that handles it (:func:`acknowledge`, called by ``tracked_run`` and the CLI).

Some libraries catch the KeyboardInterrupt themselves and exit instead (Lightning's ``fit`` turns
it into ``sys.exit(1)``), so :func:`requested` tells the code unwinding a ``SystemExit`` that it
is the interrupt's.
"""
from __future__ import annotations

import os
import signal
import threading

RESEND_SECONDS = 2.0

_acknowledged = threading.Event()
_requested = threading.Event()
_resender: threading.Thread | None = None


def install() -> None:
    """Turn SIGTERM into KeyboardInterrupt in this (main-thread) process, and note Ctrl-C too."""
    signal.signal(signal.SIGTERM, _on_sigterm)
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.signal(signal.SIGINT, _on_sigint)


def requested() -> bool:
    """Whether this process has been asked to stop (SIGTERM or Ctrl-C) since it started."""
    return _requested.is_set()


def acknowledge() -> None:
    """The interrupt reached code that handles it: stop repeating the signal."""
    _acknowledged.set()


def _on_sigint(signum: int, frame: object) -> None:
    _requested.set()
    signal.default_int_handler(signum, frame)


def _on_sigterm(signum: int, frame: object) -> None:
    global _resender
    _requested.set()
    if _acknowledged.is_set():
        return
    if _resender is None:
        _resender = threading.Thread(target=_repeat, args=(signum,), daemon=True)
        _resender.start()
    raise KeyboardInterrupt(f"terminated by signal {signum}")


def _repeat(signum: int) -> None:
    while not _acknowledged.wait(RESEND_SECONDS):
        os.kill(os.getpid(), signum)
