"""Where the YAML configs live, composing them outside a Hydra app, and checking command-line overrides."""
from __future__ import annotations

import difflib
import json
from fnmatch import fnmatch
import os
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from touchlab.errors import TouchlabError

# ${tl.abspath:outputs} in YAML: make a path absolute against the launch directory, so every
# job of a sweep (and every joblib worker) writes to the same place.
if not OmegaConf.has_resolver("tl.abspath"):
    OmegaConf.register_new_resolver("tl.abspath", lambda p: str(Path(p).expanduser().resolve()))


def _packaged_conf_dir() -> Path:
    """The configs shipped with touchlab: ``touchlab/conf`` in an installed wheel, else the checkout's ``conf/``.

    pyproject.toml ships the repository's top-level ``conf/`` as the package data ``touchlab.conf``;
    an editable install or ``PYTHONPATH=src`` runs from the checkout, where it is ``<repo>/conf``.
    """
    installed = Path(str(resources.files("touchlab") / "conf"))
    if installed.is_dir():
        return installed.resolve()
    return (Path(__file__).resolve().parents[2] / "conf").resolve()


CONF_DIR: Path = _packaged_conf_dir()

USER_CONF_ENV = "TOUCHLAB_CONF"
USER_CONF_DEFAULT = "touchlab_conf"  # a folder of this name where a job runs is the user's config folder


def user_conf_dir() -> Path | None:
    """The user's own config folder, layered over the packaged one; None when there is none.

    ``$TOUCHLAB_CONF`` when set (``touchlab JOB --config-dir DIR`` sets it for the job), else
    ``./touchlab_conf`` when that folder exists. Its ``<group>/<option>.yaml`` files add options
    (``sensor=tactip_sim_calibrated``, ``+experiment=mine``); a packaged file of the same name wins,
    as with Hydra's ``--config-dir``.
    """
    env = os.environ.get(USER_CONF_ENV)
    if env:
        return Path(env).expanduser().resolve()
    local = Path(USER_CONF_DEFAULT).resolve()
    return local if local.is_dir() else None


def conf_dirs() -> list[Path]:
    """Every folder options are read from: the packaged configs, then the user's folder if any."""
    user = user_conf_dir()
    return [CONF_DIR] + ([user] if user is not None and user != CONF_DIR and user.is_dir() else [])


def user_searchpath_override(overrides: list[str]) -> list[str]:
    """``hydra.searchpath=[file://USER]`` for the user's folder, unless the overrides set a search path."""
    user = user_conf_dir()
    if user is None or user == CONF_DIR or not user.is_dir() or any(o.startswith("hydra.searchpath") for o in overrides):
        return []  # a folder not made yet (calibrate creates it) adds nothing
    return [f"hydra.searchpath=[file://{user.as_posix()}]"]


JOBS = ("show", "collect", "import", "train", "evaluate", "follow", "reproduce", "report", "calibrate")
JOB_MODULES = {"import": "import_data"}  # job names that are Python keywords


def check_group_choices(overrides: list[str]) -> None:
    """Reject ``group=option`` overrides naming an option that does not exist (every value of a sweep),
    listing the valid ones."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    items = [o for o in overrides if "=" in o and not o.startswith(("~", "hydra"))]
    _first_choices(OverridesParser.create().parse_overrides(items))


def compose(job: str, overrides: list[str] | None = None) -> DictConfig:
    """Compose a job's config (for tests and notebooks) the way ``touchlab JOB`` would."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir

    from touchlab.plugins import load_plugins

    load_plugins()
    overrides = list(overrides or [])
    check_group_choices(overrides)
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3", job_name=job):
        return hydra_compose(config_name=job, overrides=overrides + user_searchpath_override(overrides),
                             return_hydra_config=True)


def check_overrides(job: str, overrides: list[str]) -> None:
    """Check a job's command-line overrides before Hydra runs it: one clear error naming the key.

    Catches what Hydra would accept silently or report as a stack trace: group options that do not
    exist, keys the job does not have (with the closest names), ``+key`` adding a top-level key no
    job reads, and values whose type differs from the key's default (``video=abc``, ``taps=1.5``,
    ``r_init_mm=[1,2]``), every value of a sweep included. Ranges are checked by each job's
    ``validate`` and each plugin's constructor.
    """
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException

    from touchlab.plugins import config_groups

    items = [o for o in overrides if not o.startswith("-") and ("=" in o or o.startswith("~"))]
    try:
        parsed = OverridesParser.create().parse_overrides(items)
    except HydraException as exc:
        raise TouchlabError(f"could not parse the overrides {items}: {exc}") from None
    groups = set(config_groups())
    reference = _reference(job, _first_choices(parsed), str(user_conf_dir()))  # checks every group option, sweeps included
    for override in parsed:
        key = override.key_or_group
        if key.startswith("hydra") or key in groups or override.package or override.is_delete():
            continue
        values = list(override.sweep_iterator()) if override.is_sweep_override() else [override.value()]
        found, default = _lookup(reference, key)
        if not found:
            if override.is_add() or override.is_force_add():
                if "." in key:
                    continue  # a new key inside a plugin's section: its constructor accepts or names it
                raise TouchlabError(f"+{key}: the {job} config has no key {key!r} and no job step would read it "
                                    f"({_suggest(key, reference)})")
            raise TouchlabError(f"{key}: not a key of the {job} config ({_suggest(key, reference)})")
        for value in values:
            _check_type(job, key, value, default)


def _first_choices(parsed: list[Any]) -> tuple[str, ...]:
    """The group overrides with each group's first option, every option of a sweep checked to exist."""
    from touchlab.plugins import config_groups

    groups = set(config_groups())
    choices = []
    for override in parsed:
        if override.key_or_group in groups and not override.is_delete():
            first = _group_options(override)[0]
            choices.append(f"{'+' if override.is_add() else ''}{override.key_or_group}={first}")
    return tuple(choices)


def tracking_uris(job: str, overrides: list[str]) -> list[str]:
    """The MLflow tracking URIs the job's runs would use with these overrides (every sweep value); [] when off."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    parsed = OverridesParser.create().parse_overrides(
        [o for o in overrides if not o.startswith("-") and "=" in o])
    given: dict[str, list[Any]] = {}
    for override in parsed:
        if override.key_or_group in ("tracking.uri", "tracking.enabled"):
            given[override.key_or_group] = (list(override.sweep_iterator()) if override.is_sweep_override()
                                            else [override.value()])
    if given.get("tracking.enabled") == [False]:
        return []
    if "tracking.uri" in given:
        return [str(uri) for uri in given["tracking.uri"]]
    cfg = OmegaConf.create(_reference(job, _first_choices(parsed), str(user_conf_dir())))  # the composition check_overrides made
    uri = OmegaConf.select(cfg, "tracking.uri")
    return [str(uri)] if uri is not None and cfg.tracking.get("enabled", True) else []


def _group_options(override: Any) -> list[str]:
    """Every option a group override selects, each checked to exist (a glob is matched against the group's options).

    A sweep's later values are checked here too: the sweeper composes only its first job before launching.
    """
    from hydra.core.override_parser.types import Glob

    from touchlab.plugins import available_options

    options = available_options(override.key_or_group)
    value = override.value()
    if isinstance(value, Glob):
        matches = [o for o in options if any(fnmatch(o, p) for p in value.include)
                   and not any(fnmatch(o, p) for p in value.exclude)]
        if not matches:
            raise TouchlabError(f"{override.input_line}: the glob matches no option of {override.key_or_group!r}; "
                                f"options: {', '.join(options)}")
        return matches
    names = [_option_name(override, v) for v in (override.sweep_iterator() if override.is_sweep_override() else [value])]
    for name in names:
        if name not in options:
            raise TouchlabError(f"{override.key_or_group}={name!r} is not an available option; "
                                f"valid options for {override.key_or_group!r}: {', '.join(options)}")
    return names


def _option_name(override: Any, value: Any) -> str:
    """A group's option is a name; a list, number or mapping there would crash Hydra's composer."""
    from touchlab.plugins import available_options

    if not isinstance(value, str):
        raise TouchlabError(f"{override.key_or_group}={_yaml(value)}: a config group takes an option name; "
                            f"options: {', '.join(available_options(override.key_or_group))}")
    return value


@lru_cache(maxsize=32)
def _reference(job: str, choices: tuple[str, ...], user_conf: str) -> dict[str, Any]:
    """The job's config with only the group choices applied, as plain containers (hydra section dropped).

    ``user_conf`` (the user's config folder) is part of the cache key only."""
    from hydra.errors import HydraException

    try:
        cfg = compose(job, list(choices))
    except HydraException as exc:
        raise TouchlabError(f"the {job} config does not compose with {list(choices)}: {exc}") from None
    container = OmegaConf.to_container(cfg, resolve=False)
    container.pop("hydra", None)
    return container


def _lookup(tree: dict[str, Any], dotted: str) -> tuple[bool, Any]:
    node: Any = tree
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return False, None
        node = node[part]
    return True, node


def _suggest(key: str, reference: dict[str, Any]) -> str:
    """'did you mean …' from the keys at the same level, or the list of them."""
    parent, _, leaf = key.rpartition(".")
    found, node = _lookup(reference, parent) if parent else (True, reference)
    keys = sorted(node) if found and isinstance(node, dict) else sorted(reference)
    close = difflib.get_close_matches(leaf, keys, n=3, cutoff=0.6)
    prefix = f"{parent}." if parent and found else ""
    if close:
        return "did you mean " + " or ".join(f"{prefix}{c}" for c in close) + "?"
    return f"its keys{' under ' + parent if prefix else ''} are: {', '.join(keys)}"


def _check_type(job: str, key: str, value: Any, default: Any) -> None:
    """``value`` must have the type of ``default`` (ints pass for floats; null and ${...} always pass)."""
    if value is None or default is None or (isinstance(value, str) and "${" in value):
        return
    if isinstance(default, str) and (default.startswith("${") or default == "???"):
        return  # an interpolation or a mandatory key: no type to compare with
    if isinstance(default, bool):
        ok, wanted = isinstance(value, bool), "true or false"
    elif isinstance(default, int):
        ok = not isinstance(value, bool) and (isinstance(value, int) or (isinstance(value, float) and value.is_integer()))
        wanted = "an integer"
    elif isinstance(default, float):
        ok, wanted = isinstance(value, (int, float)) and not isinstance(value, bool), "a number"
    elif isinstance(default, str):
        ok, wanted = isinstance(value, (str, int, float)) and not isinstance(value, bool), "a string"
    elif isinstance(default, list):
        ok, wanted = isinstance(value, list), "a list, e.g. [1, 2]"
    elif isinstance(default, dict):
        ok, wanted = isinstance(value, dict), "a mapping, e.g. {a: 1}"
    else:
        return
    if not ok:
        raise TouchlabError(f"{key}={_yaml(value)}: must be {wanted} (the {job} default is {_yaml(default)})")


def _yaml(value: Any) -> str:
    """A value as it is written on the command line (true, null, 'text', [1, 2])."""
    if isinstance(value, str):
        return repr(value)
    return json.dumps(value)
