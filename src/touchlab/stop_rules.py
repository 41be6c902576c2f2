"""The stop rules a 2-D and a 3-D follow share: completing a path (closed or open) and the step limit's reason.

Both the follow loops (:mod:`touchlab.follow`, :mod:`touchlab.follow3d`) and their Gymnasium environments
word a stop the same way, so each rule lives here once.
"""
from __future__ import annotations

MM = 1e-3


def completed_reason(closed: bool, length: float, reached: float, progress: float, end_tolerance: float, step: int,
                     closed_name: str, open_name: str) -> str | None:
    """The reason a follow completes at the contact of ``step``, or None: a closed path (``closed_name``) once
    ``progress`` (m) reaches its ``length``; an open one (``open_name``) once the followed point's arc length
    ``reached`` is within ``end_tolerance`` of the end, after any progress."""
    if closed and progress >= length:
        return f"completed: closed {closed_name} traversed once in {step + 1} steps"
    if not closed and reached >= length - end_tolerance and progress > 0:
        return f"completed: reached the end of the {open_name} in {step + 1} steps"
    return None


def step_limit_reason(max_steps: int, progress: float, length: float) -> str:
    """Why a follow stopped at its step limit, with how far along the path (m) it got."""
    return f"step limit: max_steps={max_steps} reached after {progress / MM:.0f} of {length / MM:.0f} mm"
