"""Extra test objects for touchlab: ``object=star_concave``, ``object=notched_rectangle``, ``object=ellipse``.

Registered through the ``touchlab.plugins`` entry point (pyproject.toml), as any outside plugin is.
"""
from pathlib import Path

from touchlab.plugins import register_config_dir


def register() -> list[str]:
    """Register every ``conf/<group>/<option>.yaml`` of this package; returns what was added."""
    return register_config_dir(Path(__file__).parent / "conf", provider="touchlab-objects-extra")
