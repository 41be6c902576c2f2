"""Example touchlab plugin: adds ``object=rounded_square`` and ``sensor=tactip_331``.

touchlab calls :func:`register` through the ``touchlab.plugins`` entry point (see pyproject.toml);
it stores this package's YAML configs in Hydra's ConfigStore, so the new options compose like the
built-in ones with no edit to touchlab itself.
"""
from pathlib import Path

from touchlab.plugins import register_config_dir


def register() -> list[str]:
    """Register every ``conf/<group>/<option>.yaml`` of this package; returns what was added."""
    return register_config_dir(Path(__file__).parent / "conf", provider="touchlab-example")
