"""A stand-in for a real arm and its tactile camera, in simulated time: the worked example of ``docs/real_arms.md``.

:class:`FakeArm` behaves as a real arm's driver does, without hardware or MuJoCo: each setpoint
takes effect ``dead_time_s`` after it is sent and the sensor follows it with a first-order lag
(``time_constant_s``); its pose is reported at
``report_rate_hz`` with ``latency_s`` delay and Gaussian noise, ``move_to`` waits until the sensor
has settled and ``move_linear`` streams one waypoint per frame interval without waiting. Time is a
simulated clock, advanced by the moves (and by waiting for a pose report), never by the wall.
:class:`FakeCamera` takes each frame ``exposure_delay_s`` before ``read`` returns it and stamps it
with that exposure time; its image is a blob as bright as the sensor is deep (so a tap's peak frame
is its deepest). The two meet on a named :class:`Bench`, as a real camera and arm meet in the lab.
"""
from __future__ import annotations

import math
from bisect import bisect_left
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from touchlab.errors import SafetyLimitError, TouchlabError
from touchlab.pose import Pose, wrap_angle
from touchlab.robot.base import RobotBackend
from touchlab.sensor.base import SensorBackend
from touchlab.validate import check_number

MM = 1e-3
CONTROL_DT = 1e-3  # the fake controller's step (s)


@dataclass
class Bench:
    """One fake arm and the cameras looking at it, sharing its simulated clock."""

    arm: "FakeArm"
    cameras: list["FakeCamera"] = field(default_factory=list)


#: Benches by name: a FakeArm registers itself, a FakeCamera finds its arm here.
BENCHES: dict[str, Bench] = {}


class FakeArm(RobotBackend):
    """A lagging, noisy arm in simulated time; keys as in the constructor (lengths in mm, times in s)."""

    def __init__(self, bench: str = "default", surface_z_mm: float = 10.0, frame_rate_hz: float = 30.0,
                 max_depth_mm: float = 6.0, time_constant_s: float = 0.05, dead_time_s: float = 0.04,
                 latency_s: float = 0.03,
                 report_rate_hz: float = 250.0, noise_mm: float = 0.01, noise_deg: float = 0.02,
                 settle_tolerance_mm: float = 0.02, seed: int = 0, name: str = "fake") -> None:
        self.name = name
        self.surface_z = check_number("robot key surface_z_mm", surface_z_mm) * MM
        self.frame_rate = check_number("robot key frame_rate_hz", frame_rate_hz, 0, open_lo=True)
        self.max_depth = check_number("robot key max_depth_mm", max_depth_mm, 0) * MM
        self.time_constant = check_number("robot key time_constant_s", time_constant_s, 0, open_lo=True)
        self.dead_time = check_number("robot key dead_time_s", dead_time_s, 0)
        self.latency = check_number("robot key latency_s", latency_s, 0)
        self.report_period = 1.0 / check_number("robot key report_rate_hz", report_rate_hz, 0, open_lo=True)
        self.noise = np.array([noise_mm * MM] * 3 + [math.radians(noise_deg)] * 3)
        self.settle_tolerance = check_number("robot key settle_tolerance_mm", settle_tolerance_mm, 0,
                                             open_lo=True) * MM
        self.clock = 0.0
        self._rng = np.random.default_rng(seed)
        self._true = Pose(z=self.surface_z + 0.05).as_array()
        self._setpoint = self._true.copy()   # the last setpoint sent
        self._acting = self._true.copy()     # the setpoint the servo is following now
        self._pending: list[tuple[float, np.ndarray]] = []  # (when it acts, setpoint) in flight
        self._next_report = 0.0
        self._times: list[float] = []        # report stamps (the time each pose was measured)
        self._measured: list[np.ndarray] = []
        self._truth: list[np.ndarray] = []   # the true pose at each stamp (for tests, not the driver)
        self._report()
        BENCHES[bench] = Bench(self)

    # -- the simulated hardware --------------------------------------------------------------
    def _run(self, duration: float) -> None:
        """Advance the clock by ``duration``: the sensor closes on the setpoint, poses are measured."""
        alpha = 1.0 - math.exp(-CONTROL_DT / self.time_constant)
        for _ in range(max(0, int(round(duration / CONTROL_DT)))):
            while self._pending and self._pending[0][0] <= self.clock + 1e-12:
                self._acting = self._pending.pop(0)[1]
            delta = self._acting - self._true
            delta[5] = wrap_angle(delta[5])
            self._true = self._true + alpha * delta
            self.clock += CONTROL_DT
            if self.clock >= self._next_report - 1e-12:
                self._report()

    def _report(self) -> None:
        self._times.append(self.clock)
        self._truth.append(self._true.copy())
        self._measured.append(self._true + self._rng.normal(0.0, 1.0, 6) * self.noise)
        self._next_report = self.clock + self.report_period

    def true_pose_at(self, time: float) -> Pose:
        """Where the sensor really was at ``time`` (what the camera sees; a driver cannot know it)."""
        return _interpolate(self._times, self._truth, time)

    # -- the driver's side: what RobotBackend asks of it --------------------------------------
    @property
    def pose(self) -> Pose:
        """The newest pose report that has arrived: measured ``latency_s`` ago, with noise."""
        arrived = bisect_left(self._times, self.clock - self.latency + 1e-12)
        return Pose.from_array(self._measured[max(0, arrived - 1)])

    @property
    def commanded_pose(self) -> Pose:
        return Pose.from_array(self._setpoint)

    def pose_at(self, time: float) -> Pose:
        """The measured pose at ``time``: waits for the reports around it to arrive, then interpolates them."""
        if time < self._times[0]:
            raise TouchlabError(f"robot={self.name}: no pose report before t={time:.3f} s (history starts at "
                                f"{self._times[0]:.3f} s)")
        wait = time + self.report_period + self.latency - self.clock
        if wait > 0:
            self._run(wait)
        return _interpolate(self._times, self._measured, time)

    def _send(self, pose: Pose) -> None:
        self._setpoint = pose.as_array()
        self._pending.append((self.clock + self.dead_time, self._setpoint))

    def check(self, pose: Pose) -> None:
        super().check(pose)
        depth = self.surface_z - pose.z
        if depth > self.max_depth + 1e-9:
            raise SafetyLimitError(f"commanded depth {depth / MM:.2f} mm below the object top exceeds the "
                                   f"safety limit max_depth_mm={self.max_depth / MM:g}")

    def move_to(self, pose: Pose) -> None:
        """Send ``pose`` and wait until the sensor has settled there and a report says so."""
        self.check(pose)
        self._send(pose)
        self._run(self.dead_time)
        settle = self.time_constant * math.log(max(1.0, self._distance() / self.settle_tolerance))
        self._run(settle + CONTROL_DT)
        self._run(self.latency)

    def _distance(self) -> float:
        return float(np.linalg.norm(self._setpoint[:3] - self._true[:3]))

    def move_linear(self, target: Pose, duration: float) -> Iterator[Pose]:
        """Stream the line to ``target``, one waypoint per frame interval, without waiting for arrival."""
        self.check(target)
        start = self.commanded_pose
        steps = max(1, int(round(duration * self.frame_rate)))
        return self._stream([start.interpolate(target, k / steps) for k in range(1, steps + 1)])

    def _stream(self, waypoints: list[Pose]) -> Iterator[Pose]:
        for pose in waypoints:
            self._send(pose)
            self._run(1.0 / self.frame_rate)
            yield pose


class FakeCamera(SensorBackend):
    """Frames of the sensor on bench ``bench``'s arm, each stamped with its exposure time (arm clock)."""

    def __init__(self, bench: str = "default", image_size: int = 32, exposure_delay_s: float = 0.015,
                 full_scale_mm: float = 5.0, name: str = "fake_camera") -> None:
        if bench not in BENCHES:
            raise TouchlabError(f"sensor={name}: no fake arm on bench {bench!r}; build robot FakeArm(bench=...) first")
        self.name = name
        self.arm = BENCHES[bench].arm
        BENCHES[bench].cameras.append(self)
        self.size = int(check_number("sensor key image_size", image_size, 8, 512, integer=True))
        self.exposure_delay = check_number("sensor key exposure_delay_s", exposure_delay_s, 0)
        self.full_scale = check_number("sensor key full_scale_mm", full_scale_mm, 0, open_lo=True) * MM
        grid = np.linspace(-1.0, 1.0, self.size)
        self._blob = np.exp(-(grid[:, None] ** 2 + grid[None, :] ** 2) / 0.3)
        self.last_timestamp = float("nan")
        #: every frame read: (tap number, exposure time, frame); the tap number counts ``reset`` calls
        self.log: list[tuple[int, float, np.ndarray]] = []
        self._resets = 0

    @property
    def image_shape(self) -> tuple[int, int]:
        return (self.size, self.size)

    def read(self) -> np.ndarray:
        exposure = max(0.0, self.arm.clock - self.exposure_delay)
        depth = self.arm.surface_z - self.arm.true_pose_at(exposure).z
        level = np.clip(depth / self.full_scale, 0.0, 1.0) * 250.0
        frame = (self._blob * level).astype(np.uint8)
        self.last_timestamp = exposure
        self.log.append((self._resets, exposure, frame))
        return frame

    def reset(self, seed: int | None = None) -> None:
        """Start a new tap in the log."""
        self._resets += 1


def _interpolate(times: list[float], values: list[np.ndarray], time: float) -> Pose:
    """Linear interpolation of the pose ``values`` stamped ``times`` at ``time`` (clamped to the ends)."""
    k = bisect_left(times, time)
    if k <= 0:
        return Pose.from_array(values[0])
    if k >= len(times):
        return Pose.from_array(values[-1])
    t0, t1 = times[k - 1], times[k]
    a, b = values[k - 1], values[k]
    delta = b - a
    delta[5] = wrap_angle(delta[5])
    return Pose.from_array(a + (time - t0) / (t1 - t0) * delta)
