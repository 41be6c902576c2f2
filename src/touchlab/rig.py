"""The simulated rig every job uses: object, MuJoCo world, robot and sensor built from one config."""
from __future__ import annotations

from dataclasses import dataclass

from omegaconf import DictConfig

from touchlab.errors import TouchlabError
from touchlab.object.base import TactileObject
from touchlab.plugins import build_kind
from touchlab.robot.base import RobotBackend
from touchlab.sensor.base import SensorBackend
from touchlab.world import World

MM = 1e-3


@dataclass
class Rig:
    """The parts of one experiment; use as a context manager so the sensor, robot and world are closed."""

    object: TactileObject
    world: World
    robot: RobotBackend
    sensor: SensorBackend

    def close(self) -> None:
        self.sensor.close()
        self.robot.close()
        self.world.close()

    def __enter__(self) -> "Rig":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def build_rig(cfg: DictConfig) -> Rig:
    """Build ``cfg.object``, a world around it (pad radius from ``cfg.sensor``), ``cfg.robot`` and ``cfg.sensor``."""
    obj = build_kind("object", cfg.object)
    pad_radius_mm = cfg.sensor.get("pad_radius_mm", 20.0)
    try:
        world = World(obj, pad_radius=float(pad_radius_mm) * MM)
    except TouchlabError as exc:
        raise TouchlabError(f"sensor key pad_radius_mm={pad_radius_mm!r}: {exc}") from None
    try:
        robot = build_kind("robot", cfg.robot, world=world)
        sensor = build_kind("sensor", cfg.sensor, world=world)
    except BaseException:
        world.close()
        raise
    return Rig(obj, world, robot, sensor)
