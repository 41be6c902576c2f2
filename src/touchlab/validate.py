"""Checks of numeric config keys: one ``TouchlabError`` naming the key, the value and the allowed range.

Every job's schema (:mod:`touchlab.schema`) and every plugin class checks its numbers with these, so a
typo such as ``taps=-5`` or ``lr=0`` fails at once with the same form of message (the key, the value,
the allowed range) instead of deep inside a run (or, worse, not at all).
"""
from __future__ import annotations

import math
from typing import Any

from omegaconf import ListConfig

from touchlab.errors import TouchlabError


def _describe(lo: float | None, hi: float | None, open_lo: bool, open_hi: bool, integer: bool) -> str:
    what = "an integer" if integer else "a number"
    if lo is not None and hi is not None:
        return f"{what} in {'(' if open_lo else '['}{lo:g}, {hi:g}{')' if open_hi else ']'}"
    if lo is not None:
        return f"{what} {'>' if open_lo else '≥'} {lo:g}"
    if hi is not None:
        return f"{what} {'<' if open_hi else '≤'} {hi:g}"
    return f"a finite {'integer' if integer else 'number'}"


def check_number(key: str, value: Any, lo: float | None = None, hi: float | None = None, *,
                 integer: bool = False, open_lo: bool = False, open_hi: bool = False) -> float:
    """``value`` as a float (an int if ``integer``) inside the given bounds, else a TouchlabError.

    Booleans, strings, lists, NaN and infinities are rejected; ``open_lo``/``open_hi`` exclude a bound.
    """
    allowed = _describe(lo, hi, open_lo, open_hi, integer)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TouchlabError(f"{key}={value!r}: must be {allowed}")
    number = float(value)
    if not math.isfinite(number) or (integer and not number.is_integer()):
        raise TouchlabError(f"{key}={value!r}: must be {allowed}")
    below = lo is not None and (number <= lo if open_lo else number < lo)
    above = hi is not None and (number >= hi if open_hi else number > hi)
    if below or above:
        raise TouchlabError(f"{key}={value!r}: must be {allowed}")
    return int(number) if integer else number


def check_range(key: str, value: Any, lo: float | None = None, hi: float | None = None) -> tuple[float, float]:
    """A ``[min, max]`` pair of numbers within [lo, hi] with min ≤ max, else a TouchlabError."""
    if not isinstance(value, (list, tuple, ListConfig)) or len(value) != 2:
        raise TouchlabError(f"{key}={value!r}: must be a [min, max] pair of numbers")
    low = check_number(f"{key}[0]", value[0], lo, hi)
    high = check_number(f"{key}[1]", value[1], lo, hi)
    if low > high:
        raise TouchlabError(f"{key}=[{low}, {high}]: the minimum must not exceed the maximum")
    return low, high
