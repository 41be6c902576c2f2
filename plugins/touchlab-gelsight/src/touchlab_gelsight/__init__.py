"""touchlab plugin adding ``sensor=gelsight_sim``, a simulated GelSight/DIGIT-style RGB sensor.

touchlab calls :func:`register` through the ``touchlab.plugins`` entry point (pyproject.toml); it
stores this package's YAML configs in Hydra's ConfigStore, so the option composes like the built-in
sensors with no edit to touchlab itself.
"""
from pathlib import Path

from touchlab.plugins import register_config_dir


def register() -> list[str]:
    """Register every ``conf/<group>/<option>.yaml`` of this package; returns what was added."""
    return register_config_dir(Path(__file__).parent / "conf", provider="touchlab-gelsight")
