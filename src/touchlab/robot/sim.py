"""The simulated robot: the sensor is a MuJoCo mocap body, so a move is setting its pose."""
from __future__ import annotations

from collections.abc import Iterator, Sequence

from touchlab.errors import SafetyLimitError, TouchlabError
from touchlab.pose import Pose
from touchlab.robot.base import RobotBackend
from touchlab.world import World

MM = 1e-3


class SimRobot(RobotBackend):
    """Moves the sensor body of ``world`` within a workspace box and a depth limit below the object top."""

    needs_world = True

    def __init__(self, world: World, frame_rate_hz: float = 30.0, max_depth_mm: float = 6.0,
                 workspace_mm: Sequence[float] = (-300, 300, -300, 300, -20, 300), name: str = "sim") -> None:
        if not float(frame_rate_hz) > 0:
            raise TouchlabError(f"robot key frame_rate_hz={frame_rate_hz!r} must be > 0")
        if not float(max_depth_mm) >= 0:
            raise TouchlabError(f"robot key max_depth_mm={max_depth_mm!r} must be >= 0")
        box = [float(v) * MM for v in workspace_mm]
        if len(box) != 6 or not all(lo < hi for lo, hi in zip(box[::2], box[1::2])):
            raise TouchlabError(
                f"robot key workspace_mm={list(workspace_mm)!r} must be [x_min, x_max, y_min, y_max, z_min, z_max] "
                "with each minimum below its maximum"
            )
        self.world = world
        self.name = name
        self.frame_rate = float(frame_rate_hz)
        self.max_depth = float(max_depth_mm) * MM
        self.workspace = box

    @property
    def surface_z(self) -> float:
        """Height of the object's top surface (m), which tap and slide depths are measured from."""
        return self.world.obj.surface_z()

    @property
    def pose(self) -> Pose:
        return self.world.sensor_pose

    def check(self, pose: Pose) -> None:
        """Refuse a pose outside the workspace box or with the pad tip deeper than ``max_depth_mm``."""
        super().check(pose)
        depth = self.world.obj.depth_below_top(pose.x, pose.y, pose.z)
        if depth > self.max_depth + 1e-9:
            raise SafetyLimitError(
                f"commanded depth {depth / MM:.2f} mm below the object top exceeds the safety limit "
                f"max_depth_mm={self.max_depth / MM:g}"
            )
        for axis, value, lo, hi in zip("xyz", (pose.x, pose.y, pose.z), self.workspace[::2], self.workspace[1::2]):
            if not lo <= value <= hi:
                raise SafetyLimitError(
                    f"commanded {axis}={value / MM:.1f} mm is outside the workspace "
                    f"[{lo / MM:g}, {hi / MM:g}] mm (robot key workspace_mm)"
                )

    def move_to(self, pose: Pose) -> None:
        self.check(pose)
        self.world.set_sensor_pose(pose)

    def move_linear(self, target: Pose, duration: float) -> Iterator[Pose]:
        """As the base class, but the target is checked when the move is requested, not when iterated."""
        self.check(target)
        return super().move_linear(target, duration)
