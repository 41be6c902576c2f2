"""Calibrating the fast sensor against the reference one: the same contacts, pin fields compared.

A *contact* is a press onto the edge (r, θ, depth), a press followed by a slide in one direction
of the sensor frame, one kept frame of a whole dynamic tap (the motion the datasets are collected
with: what a CNN sees, the way down and the way up), or a tap's *hysteresis*: a rising kept frame
minus the descending one at the same depth (how the skin's unloading differs from its loading).
Each sensor's *pin field* at a contact is the image displacement of every pin from its rest place
((pins, 2) pixels: ``last_pins − reference_pins``).
The fit looks for the ``tactip_sim`` constants whose fields match ``tactip_flex``'s over the set,
by least squares on the fields (direction and size), and reports the cosine similarity per contact.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import TypeVar

import numpy as np
from scipy.optimize import minimize

from touchlab.contour import Contour
from touchlab.motion import Motion, peak_frames, peak_window
from touchlab.robot.base import RobotBackend
from touchlab.sensor.base import SensorBackend

MM = 1e-3
PRESS_FRAMES = 10  # frames of the press from above the surface to the contact depth
HOLD_FRAMES = 2  # default frames held at the bottom before the field is read (the reference settles)
T = TypeVar("T")


@dataclass(frozen=True)
class Contact:
    """One calibration contact on the edge: ``r`` (m, + off the object), ``theta`` (rad), ``depth`` (m)
    below the surface; a slide adds ``slide_direction`` (rad in the sensor frame) and its distance; a
    lift rises ``lift`` (m) after the press, at the press's speed, and is read on the way up (a
    tap's unloading frames, which differ from its loading ones at the same depth); a ``frame`` is
    that index of the frames kept around the peak of a dynamic tap at (r, θ), ``depth`` its bottom;
    with ``hysteresis`` the contact is kept frame ``n − 1 − frame`` (rising) minus ``frame`` (descending)."""

    r: float
    theta: float
    depth: float
    slide_direction: float | None = None
    slide_distance: float = 0.0
    slide_frames: int = 0
    lift: float = 0.0
    frame: int | None = None
    hysteresis: bool = False

    @property
    def kind(self) -> str:
        if self.frame is not None:
            return "hysteresis" if self.hysteresis else "frame"
        if self.slide_direction is not None:
            return "slide"
        return "lift" if self.lift > 0 else "tap"

    @property
    def label(self) -> str:
        if self.hysteresis:
            return (f"tap r {self.r / MM:+.1f} mm, θ {math.degrees(self.theta):+.0f}°, way up − way down "
                    f"(kept frames, descending {self.frame + 1})")
        if self.frame is not None:
            return f"tap r {self.r / MM:+.1f} mm, θ {math.degrees(self.theta):+.0f}°, kept frame {self.frame + 1}"
        text = f"r {self.r / MM:+.0f} mm, θ {math.degrees(self.theta):+.0f}°, {self.depth / MM:.1f} mm deep"
        if self.slide_direction is not None:
            text += f", slide {math.degrees(self.slide_direction):.0f}°"
        if self.lift > 0:
            text += f", lifted {self.lift / MM:.1f} mm"
        return text


def contact_set(r_mm: Sequence[float], theta_deg: Sequence[float], depth_mm: Sequence[float],
                slide_directions_deg: Sequence[float], slide_r_mm: float, slide_depth_mm: float,
                slide_distance_mm: float, slide_frames: int, lift_mm: Sequence[float] = (),
                tap_r_mm: Sequence[float] = (), tap_theta_deg: Sequence[float] = (), frames_kept: int = 7,
                tap_depth_mm: float = 3.5, hysteresis: bool = False) -> list[Contact]:
    """Every (r, θ, depth) press, each also lifted by every ``lift_mm`` short of its depth, one slide per
    direction, then the ``frames_kept`` kept frames of a dynamic tap at every (``tap_r_mm``, ``tap_theta_deg``)
    and, with ``hysteresis``, each of those taps' ``frames_kept // 2`` differences way up − way down."""
    taps = [Contact(r * MM, math.radians(t), d * MM) for d in depth_mm for r in r_mm for t in theta_deg]
    taps += [Contact(r * MM, math.radians(t), d * MM, lift=u * MM)
             for u in lift_mm if u > 0 for d in depth_mm if u < d for r in r_mm for t in theta_deg]
    slides = [Contact(slide_r_mm * MM, 0.0, slide_depth_mm * MM, math.radians(a), slide_distance_mm * MM,
                      int(slide_frames)) for a in slide_directions_deg]
    frames = [Contact(r * MM, math.radians(t), tap_depth_mm * MM, frame=k)
              for r in tap_r_mm for t in tap_theta_deg for k in range(int(frames_kept))]
    if hysteresis:
        frames += [Contact(r * MM, math.radians(t), tap_depth_mm * MM, frame=k, hysteresis=True)
                   for r in tap_r_mm for t in tap_theta_deg for k in range(int(frames_kept) // 2)]
    return taps + slides + frames


def run_contact(robot: RobotBackend, sensor: SensorBackend, contour: Contour, index: int, contact: Contact,
                start_above: float = 1.5 * MM, hold_frames: int = HOLD_FRAMES) -> np.ndarray:
    """Press (and slide) ``sensor`` through ``contact`` at contour point ``index``; its pin field (pixels)."""
    pose = contour.edge_pose(index, contact.r, contact.theta)
    top = robot.surface_z
    robot.move_to(pose.moved(z=top + start_above))
    sensor.reset(seed=0)
    sensor.read()
    for z in np.linspace(top + start_above, top - contact.depth, PRESS_FRAMES + 1)[1:]:
        robot.move_to(pose.moved(z=float(z)))
        sensor.read()
    for _ in range(hold_frames):
        sensor.read()
    if contact.lift > 0:
        bottom = robot.pose
        press_step = (start_above + contact.depth) / PRESS_FRAMES
        frames = max(1, math.ceil(contact.lift / press_step - 1e-9))
        for z in np.linspace(bottom.z, bottom.z + contact.lift, frames + 1)[1:]:
            robot.move_to(bottom.moved(z=float(z)))
            sensor.read()
    if contact.slide_direction is not None:
        bottom = robot.pose
        heading = bottom.yaw + contact.slide_direction
        for k in range(1, contact.slide_frames + 1):
            step = contact.slide_distance * k / contact.slide_frames
            robot.move_to(bottom.moved(x=bottom.x + step * math.cos(heading), y=bottom.y + step * math.sin(heading)))
            sensor.read()
    field = sensor.pin_field()
    robot.move_to(robot.pose.moved(z=top + start_above))
    return field


class _PinRecorder:
    """Passes a sensor's frames through and keeps each frame's pin field (pixels) as it is read."""

    def __init__(self, sensor: SensorBackend) -> None:
        self.sensor, self.fields = sensor, []

    @property
    def last_timestamp(self) -> float:
        """The wrapped sensor's frame time, so the robot pairs the frame with its pose as usual."""
        return self.sensor.last_timestamp

    def read(self) -> np.ndarray:
        image = self.sensor.read()
        self.fields.append(self.sensor.pin_field())
        return image


def run_tap_frames(robot: RobotBackend, sensor: SensorBackend, contour: Contour, index: int, tap: Motion, r: float,
                   theta: float, frames_kept: int) -> list[np.ndarray]:
    """The pin fields of the ``frames_kept`` frames a dataset keeps of one tap at (``r``, ``theta``).

    The tap and the choice of frames (around the peak of the sensor's own images) are the ones
    ``touchlab collect`` makes, so each sensor is compared on the frames a model would see of it.
    """
    recorder = _PinRecorder(sensor)
    sensor.reset(seed=0)
    result = tap.record(robot, recorder, contour.edge_pose(index, r, theta, 0.0))
    _, peak = peak_frames(result.frames, frames_kept, return_peak=True)
    return recorder.fields[peak_window(peak, frames_kept, len(result.frames))]


def measure_fields(robot: RobotBackend, sensor: SensorBackend, contour: Contour, index: int,
                   contacts: Iterable[Contact], tap: Motion | None = None, hold_frames: int = HOLD_FRAMES,
                   frames_kept: int = 7) -> list[np.ndarray]:
    """Each contact's pin field, in order; the kept frames (and hysteresis) at one (r, θ) come from one tap."""
    fields, taps = [], {}
    for contact in contacts:
        if contact.frame is None:
            fields.append(run_contact(robot, sensor, contour, index, contact, hold_frames=hold_frames))
            continue
        if tap is None:
            raise ValueError("tap-frame contacts need the tap motion")
        key = (contact.r, contact.theta)
        if key not in taps:
            taps[key] = run_tap_frames(robot, sensor, contour, index, tap, contact.r, contact.theta, frames_kept)
        kept = taps[key]
        fields.append(kept[-1 - contact.frame] - kept[contact.frame] if contact.hysteresis else kept[contact.frame])
    return fields


def cosine_similarity(a: np.ndarray, b: np.ndarray) -> float:
    """Cosine of the angle between two pin fields taken as flat vectors (1 = same pattern).

    0 if only one of them moved; NaN if neither did (a contact that touches nothing in either sensor
    says nothing about their agreement, so the means leave it out).
    """
    a, b = np.ravel(a), np.ravel(b)
    norm = float(np.linalg.norm(a) * np.linalg.norm(b))
    if norm > 0:
        return float(a @ b / norm)
    return float("nan") if not a.any() and not b.any() else 0.0


def similarities(reference: Sequence[np.ndarray], fields: Sequence[np.ndarray]) -> np.ndarray:
    """Per-contact cosine similarity (NaN where neither sensor's pins moved)."""
    return np.array([cosine_similarity(r, f) for r, f in zip(reference, fields)])


def size_ratios(reference: Sequence[np.ndarray], fields: Sequence[np.ndarray]) -> np.ndarray:
    """Per-contact ‖f‖ / ‖f_ref‖: how large the fast sensor's field is (NaN where the reference's pins did not move)."""
    return np.array([float(np.linalg.norm(f) / np.linalg.norm(r)) if np.any(r) else float("nan")
                     for r, f in zip(reference, fields)])


def relative_error(reference: Sequence[np.ndarray], fields: Sequence[np.ndarray],
                   weights: Sequence[float] | None = None) -> float:
    """Weighted mean over the contacts of ‖f − f_ref‖² / ‖f_ref‖²: 0 when the fields match in direction and size.

    Each contact counts alike unless ``weights`` (one per contact) says otherwise, so the light
    touches (the pad just over the edge, whose small fields a model must still tell apart) weigh as
    much as the deep presses. Contacts whose reference pins did not move are left out.
    """
    weights = np.ones(len(reference)) if weights is None else np.asarray(weights, dtype=float)
    terms = [(w, float(np.sum((f - r) ** 2)) / float(np.sum(r ** 2)))
             for r, f, w in zip(reference, fields, weights) if np.any(r) and w > 0]
    if not terms:
        return float("inf")
    w, e = np.array(terms).T
    return float(np.sum(w * e) / np.sum(w))


@dataclass(frozen=True)
class FitResult:
    """The fitted constants, the fields they give, and how the search went."""

    values: dict[str, float]
    fields: list[np.ndarray]
    error: float
    evaluations: int


def minimise_bounded(score: Callable[[dict[str, float]], tuple[float, T]], start: dict[str, float],
                     bounds: dict[str, tuple[float, float]], max_evaluations: int,
                     progress: Callable[[int, float], None] | None = None) -> tuple[dict[str, float], float, T, int]:
    """Minimise ``score(values)[0]`` over the constants named in ``start`` within ``bounds`` (bounded Powell,
    at most ``max_evaluations`` trials, each cached): the best values, their score, what ``score`` returned
    with it (``[1]``: the fields or images it was measured on) and how many trials were made."""
    names = list(start)
    lo = np.array([bounds[n][0] for n in names], dtype=float)
    hi = np.array([bounds[n][1] for n in names], dtype=float)
    cache: dict[tuple[float, ...], tuple[float, T]] = {}

    def unpack(x: np.ndarray) -> dict[str, float]:
        return {n: float(v) for n, v in zip(names, np.clip(x, lo, hi))}

    def objective(x: np.ndarray) -> float:
        key = tuple(np.round(np.clip(x, lo, hi), 6))
        if key not in cache:
            cache[key] = score(unpack(np.array(key)))
            if progress is not None:
                progress(len(cache), min(v[0] for v in cache.values()))
        return cache[key][0]

    x0 = np.clip([start[n] for n in names], lo, hi)
    minimize(objective, x0, method="Powell", bounds=list(zip(lo, hi)),
             options={"maxfev": int(max_evaluations), "xtol": 1e-3, "ftol": 1e-4})
    best = min(cache, key=lambda k: cache[k][0])  # every trial is cached, whatever Powell returned
    return unpack(np.array(best)), cache[best][0], cache[best][1], len(cache)


def fit_constants(measure: Callable[[dict[str, float]], list[np.ndarray]], reference: list[np.ndarray],
                  start: dict[str, float], bounds: dict[str, tuple[float, float]], max_evaluations: int,
                  progress: Callable[[int, float], None] | None = None,
                  weights: Sequence[float] | None = None) -> FitResult:
    """Minimise :func:`relative_error` (with ``weights``) over the constants named in ``start`` (bounded Powell).

    ``measure(values)`` returns the fast sensor's fields for the contact set with those values.
    """
    def score(values: dict[str, float]) -> tuple[float, list[np.ndarray]]:
        fields = measure(values)
        return relative_error(reference, fields, weights), fields

    values, error, fields, evaluations = minimise_bounded(score, start, bounds, max_evaluations, progress)
    return FitResult(values, fields, error, evaluations)
