"""Building plugins from config, discovering external plugin packages, and listing every option.

Everything configurable is built through :func:`build`, which instantiates with Hydra and checks
the type, so a wrong ``_target_`` or a bad argument becomes one message naming the option.
External packages declare an entry point in the group ``touchlab.plugins``; the function it names
is called once and usually calls :func:`register_config_dir` on its own YAML folder.
"""
from __future__ import annotations

import importlib
import logging
import warnings
from dataclasses import dataclass
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any, TypeVar

from hydra.core.config_store import ConfigStore
from hydra.errors import InstantiationException
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from touchlab.config_dirs import conf_dirs
from touchlab.errors import TouchlabError

log = logging.getLogger(__name__)

ENTRY_POINT_GROUP = "touchlab.plugins"

# Plugin kinds and the base class each must subclass ("module:Class", imported on demand so that
# listing plugins does not import torch).
KINDS: dict[str, str] = {
    "object": "touchlab.object.base:TactileObject",
    "robot": "touchlab.robot.base:RobotBackend",
    "sensor": "touchlab.sensor.base:SensorBackend",
    "model": "touchlab.model.base:EdgePoseModel",
    "motion": "touchlab.motion.base:Motion",
    "perception": "touchlab.perception.base:Perception",
    "policy": "touchlab.policy.base:Policy",
    "translator": "touchlab.translation.base:ImageTranslator",
}

T = TypeVar("T")


def base_class(kind: str) -> type:
    """The base class every plugin of ``kind`` must subclass."""
    if kind not in KINDS:
        raise TouchlabError(f"unknown plugin kind {kind!r}; kinds are: {', '.join(KINDS)}")
    module, name = KINDS[kind].split(":")
    return getattr(importlib.import_module(module), name)


def build(cfg: DictConfig | dict, expect: type[T], kind: str | None = None, **kwargs: Any) -> T:
    """Instantiate ``cfg`` (a node with ``_target_``) and check it is an ``expect``.

    ``kind`` (e.g. ``"sensor"``) only improves the error message; ``kwargs`` are passed to the
    constructor as they are (e.g. ``world=...``; Hydra would turn a dataclass into config).
    """
    label = kind or expect.__name__
    name = _option_name(cfg)
    if cfg is None or "_target_" not in cfg:
        raise TouchlabError(f"{label} config {name!r} has no _target_; it must name the class to build")
    try:
        obj = instantiate(cfg, _partial_=True, _convert_="partial")(**kwargs)
    except InstantiationException as exc:
        cause = exc.__cause__ or exc
        if isinstance(cause, TouchlabError):
            raise TouchlabError(f"{label}={name}: {cause}") from None
        raise TouchlabError(f"could not build {label}={name} ({cfg['_target_']}): {cause}") from None
    except TouchlabError as exc:
        raise TouchlabError(f"{label}={name}: {exc}") from None
    except Exception as exc:  # noqa: BLE001 - whatever the constructor raised, named with the option
        raise TouchlabError(f"could not build {label}={name} ({cfg['_target_']}): {exc}") from None
    if not isinstance(obj, expect):
        raise TouchlabError(
            f"{label}={name} built a {type(obj).__name__}, which is not a {expect.__name__}; "
            f"its _target_ {cfg['_target_']} must subclass {expect.__module__}.{expect.__name__}"
        )
    return obj


def build_kind(kind: str, cfg: DictConfig | dict, **kwargs: Any) -> Any:
    """:func:`build` with the base class looked up from the plugin kind."""
    return build(cfg, base_class(kind), kind=kind, **kwargs)


def _option_name(cfg: Any) -> str:
    if isinstance(cfg, DictConfig | dict) and "name" in cfg:
        return str(cfg["name"])
    if isinstance(cfg, DictConfig | dict) and "_target_" in cfg:
        return str(cfg["_target_"]).rsplit(".", 1)[-1]
    return "?"


def register_config_dir(path: str | Path, provider: str = "plugin") -> list[str]:
    """Store every ``<group>/<option>.yaml`` under ``path`` in Hydra's ConfigStore.

    This is how external plugins add options (``sensor=digit``) without editing the core;
    it avoids Hydra's SearchPathPlugin discovery, which breaks under editable installs.
    Returns the ``group/option`` names registered.
    """
    root = Path(path)
    if not root.is_dir():
        raise TouchlabError(f"plugin config folder {root} does not exist")
    store = ConfigStore.instance()
    added = []
    for yaml_file in sorted(root.glob("*/*.yaml")):
        group, option = yaml_file.parent.name, yaml_file.stem
        store.store(group=group, name=option, node=OmegaConf.load(yaml_file), provider=provider)
        added.append(f"{group}/{option}")
    return added


@dataclass
class PluginStatus:
    """One external plugin package: its entry-point name, what it registered, or why it failed."""

    name: str
    value: str
    ok: bool
    detail: str


_loaded: list[PluginStatus] | None = None


def load_plugins(reload: bool = False) -> list[PluginStatus]:
    """Call every ``touchlab.plugins`` entry point once; a broken one is reported and skipped."""
    global _loaded
    if _loaded is not None and not reload:
        return _loaded
    statuses = []
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        try:
            registered = ep.load()()
            detail = ", ".join(registered) if registered else "loaded"
            statuses.append(PluginStatus(ep.name, ep.value, True, detail))
        except Exception as exc:  # a broken plugin must not take the core down
            message = f"plugin {ep.name!r} ({ep.value}) failed to load and was skipped: {type(exc).__name__}: {exc}"
            warnings.warn(message, RuntimeWarning, stacklevel=2)
            statuses.append(PluginStatus(ep.name, ep.value, False, f"{type(exc).__name__}: {exc}"))
    _loaded = statuses
    return statuses


def available_options(group: str) -> list[str]:
    """Every option of a config group: the packaged YAMLs, the user's config folder's and those plugins stored."""
    options = {p.stem for root in conf_dirs() for p in (root / group).glob("*.yaml")}
    options |= set(_stored_options(group))
    return sorted(options)


def _stored_options(group: str) -> dict[str, Any]:
    """The options plugins stored in Hydra's ConfigStore for ``group``: name -> its config node."""
    repo = ConfigStore.instance().repo
    for part in group.split("/"):
        repo = repo.get(part, {}) if isinstance(repo, dict) else {}
    return {name.removesuffix(".yaml"): node.node for name, node in repo.items() if not isinstance(node, dict)}


def config_groups() -> list[str]:
    """The plugin config groups (one per kind) plus the other top-level groups of the config folders."""
    groups = {p.name for root in conf_dirs() for p in root.iterdir()
              if p.is_dir() and not p.name.startswith(("_", "."))}
    groups |= {g for g in ConfigStore.instance().repo if isinstance(ConfigStore.instance().repo[g], dict)}
    groups.discard("hydra")
    return sorted(groups)


def option_problem(group: str, option: str) -> str | None:
    """Why ``group=option`` cannot be built, or None: every ``_target_`` in it must import (nothing is built)."""
    from hydra.utils import get_object

    node = _option_node(group, option)
    if node is None:
        return None
    for target in _targets(OmegaConf.to_container(node, resolve=False)):
        try:
            get_object(target)
        except Exception as exc:  # noqa: BLE001 - whatever stops the import is the reason shown
            cause = exc.__cause__ or exc
            return f"_target_ {target}: {type(cause).__name__}: {cause}"
    return None


def _option_node(group: str, option: str) -> Any:
    """The option's YAML as written (a file of a config folder, else what a plugin stored)."""
    for root in conf_dirs():
        path = root / group / f"{option}.yaml"
        if path.is_file():
            return OmegaConf.load(path)
    return _stored_options(group).get(option)


def _targets(tree: Any) -> list[str]:
    """Every ``_target_`` string in a config tree (nested ones included; interpolations skipped)."""
    if isinstance(tree, dict):
        own = [tree["_target_"]] if isinstance(tree.get("_target_"), str) and "${" not in tree["_target_"] else []
        return own + [t for key, value in tree.items() if key != "_target_" for t in _targets(value)]
    if isinstance(tree, list):
        return [t for value in tree for t in _targets(value)]
    return []


def option_targets(group: str) -> dict[str, list[str]]:
    """Each class a registered option of ``group`` names as its top-level ``_target_`` (packaged, the user's
    config folder's and plugin-stored options, interpolations skipped), with the options naming it; nothing
    is imported."""
    load_plugins()
    targets: dict[str, list[str]] = {}
    for option in available_options(group):
        node = _option_node(group, option)
        tree = OmegaConf.to_container(node, resolve=False) if isinstance(node, DictConfig) else node
        target = tree.get("_target_") if isinstance(tree, dict) else None
        if isinstance(target, str) and "${" not in target:
            targets.setdefault(target, []).append(option)
    return targets
