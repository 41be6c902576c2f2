"""Where the YAML configs live, composing them outside a Hydra app, and checking group choices."""
from __future__ import annotations

import os
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from touchlab.errors import TouchlabError

# ${tl.abspath:outputs} in YAML: make a path absolute against the launch directory, so every
# job of a sweep (and every joblib worker) writes to the same place.
if not OmegaConf.has_resolver("tl.abspath"):
    OmegaConf.register_new_resolver("tl.abspath", lambda p: str(Path(p).expanduser().resolve()))


def _find_conf_dir() -> Path:
    env = os.environ.get("TOUCHLAB_CONF")
    if env:
        return Path(env).resolve()
    # src/touchlab/config.py -> repository root /conf (editable install or source checkout).
    return (Path(__file__).resolve().parents[2] / "conf").resolve()


CONF_DIR: Path = _find_conf_dir()

JOBS = ("show", "collect", "import", "train", "evaluate", "follow", "reproduce", "report")
JOB_MODULES = {"import": "import_data"}  # job names that are Python keywords


def check_group_choices(overrides: list[str]) -> None:
    """Reject ``group=option`` overrides naming an option that does not exist, listing the valid ones."""
    from touchlab.plugins import available_options, config_groups

    groups = set(config_groups())
    for item in overrides:
        if "=" not in item or item.startswith(("+", "~", "hydra")):
            continue
        key, value = item.split("=", 1)
        key = key.lstrip("+")
        if key not in groups or "," in value or value.startswith(("choice(", "range(", "glob(")):
            continue
        options = available_options(key)
        if value not in options:
            raise TouchlabError(
                f"{key}={value!r} is not an available option; valid options for {key!r}: {', '.join(options)}"
            )


def compose(job: str, overrides: list[str] | None = None) -> DictConfig:
    """Compose a job's config (for tests and notebooks) the way ``touchlab JOB`` would."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir

    from touchlab.plugins import load_plugins

    load_plugins()
    overrides = list(overrides or [])
    check_group_choices(overrides)
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3", job_name=job):
        return hydra_compose(config_name=job, overrides=overrides, return_hydra_config=True)
