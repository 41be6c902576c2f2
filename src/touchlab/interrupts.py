"""SIGTERM as a reliable Ctrl-C: the job unwinds, its MLflow run ends KILLED, its data are kept.

A KeyboardInterrupt raised from a signal handler can land inside a finaliser (an h5py object
being freed, say), where Python prints and drops it and the job runs on. So the first SIGTERM or Ctrl-C also
starts a thread that repeats the signal every few seconds until the interrupt is acknowledged by
the code that handles it (:func:`acknowledge`, called by ``tracked_run`` and the CLI). The dropped
interrupt is not printed (``sys.unraisablehook``): the repeat carries it, and a stop prints one line.

Some libraries catch the KeyboardInterrupt themselves and exit instead (Lightning's ``fit`` turns
it into ``sys.exit(1)``), so :func:`requested` tells the code unwinding a ``SystemExit`` that it
is the interrupt's. The MLflow run a stop ended KILLED is noted (:func:`note_killed_run`) for the
one line the CLI prints about the stop.
"""
from __future__ import annotations

import os
import signal
import sys
import threading

RESEND_SECONDS = 2.0

_acknowledged = threading.Event()
_requested = threading.Event()
_resender: threading.Thread | None = None
_signal: int | None = None
_killed_run: tuple[str, str] | None = None


def install() -> None:
    """Turn SIGTERM into KeyboardInterrupt in this (main-thread) process, and note Ctrl-C too."""
    signal.signal(signal.SIGTERM, _on_stop)
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.signal(signal.SIGINT, _on_stop)
    if sys.unraisablehook is not _quiet_interrupts:
        _quiet_interrupts.previous = sys.unraisablehook  # type: ignore[attr-defined]
        sys.unraisablehook = _quiet_interrupts


def _quiet_interrupts(unraisable: "sys.UnraisableHookArgs") -> None:
    """Drop, unprinted, a stop's KeyboardInterrupt that landed in a finaliser (the repeated signal
    carries it); every other unraisable exception goes to the hook that was there before."""
    if isinstance(unraisable.exc_value, KeyboardInterrupt) and _requested.is_set():
        return
    _quiet_interrupts.previous(unraisable)  # type: ignore[attr-defined]


def requested() -> bool:
    """Whether this process has been asked to stop (SIGTERM or Ctrl-C) since it started."""
    return _requested.is_set()


def stop_signal() -> int:
    """The signal that asked this process to stop: SIGTERM, else SIGINT (Ctrl-C, or a KeyboardInterrupt raised in code)."""
    return _signal if _signal is not None else int(signal.SIGINT)


def note_killed_run(run_id: str, uri: str) -> None:
    """Record the MLflow run a stop ended KILLED (the outermost run ends last and is the one kept)."""
    global _killed_run
    _killed_run = (run_id, uri)


def killed_run() -> tuple[str, str] | None:
    """``(run id, tracking URI)`` of the last MLflow run a stop ended KILLED, or None."""
    return _killed_run


def acknowledge() -> None:
    """The interrupt reached code that handles it: stop repeating the signal."""
    _acknowledged.set()


def _on_stop(signum: int, frame: object) -> None:
    """Ctrl-C and SIGTERM alike: note the signal, raise KeyboardInterrupt, and repeat it until acknowledged
    (a dropped interrupt would otherwise leave the job running)."""
    global _resender
    _note_signal(signum)
    if _acknowledged.is_set():
        return
    if _resender is None:
        _resender = threading.Thread(target=_repeat, args=(signum,), daemon=True)
        _resender.start()
    raise KeyboardInterrupt(f"stopped by signal {signum}")


def _note_signal(signum: int) -> None:
    global _signal
    if _signal is None:
        _signal = signum
    _requested.set()


def _repeat(signum: int) -> None:
    while not _acknowledged.wait(RESEND_SECONDS):
        os.kill(os.getpid(), signum)
