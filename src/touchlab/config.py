"""Composing job configs outside a Hydra app (from the folders of :mod:`touchlab.config_dirs`) and checking
command-line overrides."""
from __future__ import annotations

import copy
import dataclasses
import difflib
import itertools
import json
import keyword
import typing
from fnmatch import fnmatch
from typing import Any, Dict, List

from omegaconf import MISSING, DictConfig, ListConfig, OmegaConf, open_dict
from omegaconf.errors import ConfigTypeError, ValidationError

import touchlab.resolvers  # noqa: F401  (registers the ${tl.abspath:...} resolver conf/base.yaml uses)
from touchlab.config_dirs import CONF_DIR, user_conf_dir
from touchlab.errors import TouchlabError
from touchlab.plugins import available_options, config_groups, load_plugins
from touchlab.schema import check_config, plugin_sections  # importing it stores the jobs' schemas in the ConfigStore


def user_searchpath_override(overrides: list[str]) -> list[str]:
    """``hydra.searchpath=[file://USER]`` for the user's folder, unless the overrides set a search path."""
    user = user_conf_dir()
    if user is None or user == CONF_DIR or not user.is_dir() or any(o.startswith("hydra.searchpath") for o in overrides):
        return []  # a folder not made yet (calibrate creates it) adds nothing
    return [f"hydra.searchpath=[file://{user.as_posix()}]"]


JOBS = ("show", "collect", "import", "train", "evaluate", "follow", "reproduce", "transfer", "report", "calibrate",
        "calibrate-real", "translate", "train-policy", "adapt", "correct")
JOB_MODULES = {"import": "import_data", "calibrate-real": "calibrate_real", "train-policy": "train_policy"}  # job names that are not module names


def check_group_choices(overrides: list[str]) -> None:
    """Reject ``group=option`` overrides naming an option that does not exist (every value of a sweep),
    listing the valid ones."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    groups = set(config_groups())
    items = [o for o in overrides if "=" in o and not o.startswith(("~", "hydra"))]
    for override in OverridesParser.create().parse_overrides(items):
        if override.key_or_group in groups and not override.is_delete():
            _group_options(override)


def compose(job: str, overrides: list[str] | None = None) -> DictConfig:
    """Compose a job's config (for tests and notebooks) the way ``touchlab JOB`` would."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir

    load_plugins()
    overrides = list(overrides or [])
    check_group_choices(overrides)
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3", job_name=job):
        return hydra_compose(config_name=job, overrides=overrides + user_searchpath_override(overrides),
                             return_hydra_config=True)


def check_overrides(job: str, overrides: list[str]) -> None:
    """Check a job's command-line overrides before Hydra runs it: one clear error naming the key.

    Every job of a sweep is checked before any starts: each combination of the swept groups'
    options is composed once (its schema types every key; a plugin section's keys are typed like
    their defaults), each combination of the other overrides' values is set on it, and the job's
    schema checks its ranges (:func:`touchlab.schema.check_config`). Caught: options that do not
    exist, keys the job (or that group option) does not have, with the closest names, ``+key`` adding
    a top-level key no job reads, values of the wrong type and values out of range.
    """
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException

    items = [o for o in overrides if not o.startswith("-") and ("=" in o or o.startswith("~"))]
    try:
        parsed = OverridesParser.create().parse_overrides(items)
    except HydraException as exc:
        raise TouchlabError(f"could not parse the overrides {items}: {exc}") from None
    groups = set(config_groups())
    group_overrides = [o for o in parsed if o.key_or_group in groups and not o.is_delete()]
    value_overrides = [o for o in parsed if not o.key_or_group.startswith("hydra") and o.key_or_group not in groups
                       and not o.package and not o.is_delete()]
    options = [[_choice(o, name) for name in _group_options(o)] for o in group_overrides]
    values = [list(o.sweep_iterator()) if o.is_sweep_override() else [o.value()] for o in value_overrides]
    combinations = list(itertools.product(*options))
    for choices, reference in zip(combinations, _references(job, combinations)):
        cfg = copy.deepcopy(reference)
        swept = [c for c, opts in zip(choices, options) if len(opts) > 1]
        try:
            for combination in itertools.product(*values):
                for override, value in zip(value_overrides, combination):
                    add = override.is_add() or override.is_force_add()
                    set_value(job, cfg, override.key_or_group, value, add=add)
                check_config(job, cfg, resolvable_only=True)
        except TouchlabError as exc:
            raise TouchlabError(f"{exc} (in the sweep's job with {' '.join(swept)})" if swept else str(exc)) from None


def _choice(override: Any, option: str) -> str:
    """One option of a group override as an override of its own (``+experiment=x``, ``sensor@reference=y``)."""
    package = f"@{override.package}" if override.package else ""
    return f"{'+' if override.is_add() else ''}{override.key_or_group}{package}={option}"


def _first_choices(parsed: list[Any]) -> tuple[str, ...]:
    """The group overrides with each group's first option."""
    groups = set(config_groups())
    return tuple(_choice(o, _group_options(o)[0]) for o in parsed if o.key_or_group in groups and not o.is_delete())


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
    (cfg,) = _references(job, [_first_choices(parsed)])  # the composition check_overrides made
    uri = OmegaConf.select(cfg, "tracking.uri")
    return [str(uri)] if uri is not None and cfg.tracking.get("enabled", True) else []


def _group_options(override: Any) -> list[str]:
    """Every option a group override selects, each checked to exist (a glob is matched against the group's options)."""
    from hydra.core.override_parser.types import Glob

    options = available_options(override.key_or_group)
    value = override.value()
    if isinstance(value, Glob):
        matches = [o for o in options if any(fnmatch(o, p) for p in value.include)
                   and not any(fnmatch(o, p) for p in value.exclude)]
        if not matches:
            raise TouchlabError(f"{override.input_line}: the glob matches no option of {override.key_or_group!r}; "
                                f"options: {', '.join(options)}")
        return matches
    names = list(override.sweep_iterator()) if override.is_sweep_override() else [value]
    for name in names:
        if not isinstance(name, str):  # a list, number or mapping there would crash Hydra's composer
            raise TouchlabError(f"{override.key_or_group}={_yaml(name)}: a config group takes an option name; "
                                f"options: {', '.join(options)}")
        if name not in options:
            raise TouchlabError(f"{override.key_or_group}={name!r} is not an available option; "
                                f"{did_you_mean(name, options)}valid options for {override.key_or_group!r}: "
                                f"{', '.join(options)}")
    return names


_REFERENCES: dict[tuple[str, tuple[str, ...], str], DictConfig] = {}


def _references(job: str, combinations: list[tuple[str, ...]]) -> list[DictConfig]:
    """The job's config for each combination of group choices (hydra section dropped, each plugin section
    typed like its defaults), composed in one Hydra context (a context costs more than a composition)."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.errors import HydraException

    user = str(user_conf_dir())
    todo = [c for c in combinations if (job, c, user) not in _REFERENCES]
    if todo:
        load_plugins()
        if len(_REFERENCES) > 64:
            _REFERENCES.clear()
        with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3", job_name=job):
            for choices in todo:
                try:
                    cfg = hydra_compose(config_name=job, overrides=[*choices, *user_searchpath_override(list(choices))],
                                        return_hydra_config=True)
                except HydraException as exc:
                    hint = " (every key of a job is a field of its dataclass in touchlab/schema.py)" \
                        if "not in '" in str(exc) else ""
                    raise TouchlabError(f"the {job} config does not compose with {list(choices)}: {exc}{hint}") from None
                with open_dict(cfg):
                    del cfg["hydra"]
                    for key in plugin_sections(job):
                        if isinstance(cfg.get(key), DictConfig):
                            cfg[key] = _typed_like_defaults(cfg[key])
                _REFERENCES[(job, choices, user)] = cfg
    return [_REFERENCES[(job, c, user)] for c in combinations]


def _typed_like_defaults(section: DictConfig) -> DictConfig:
    """A plugin's section whose keys take only values of their default's type (null, ${...} and ??? keys: any)."""
    raw = OmegaConf.to_container(section, resolve=False)
    kinds = {bool: bool, int: int, float: float, str: str, list: List[Any], dict: Dict[str, Any]}

    def kind(value: Any) -> Any:
        interpolated = isinstance(value, str) and ("${" in value or value == "???")
        return Any if value is None or interpolated else kinds.get(type(value), Any)

    if not all(isinstance(k, str) and k.isidentifier() and not keyword.iskeyword(k) for k in raw):
        return section
    fields = [(k, kind(v), dataclasses.field(default=MISSING)) for k, v in raw.items()]
    typed = OmegaConf.merge(OmegaConf.structured(dataclasses.make_dataclass("PluginSection", fields)), raw)
    OmegaConf.set_struct(typed, True)
    return typed


def set_value(job: str, cfg: DictConfig, key: str, value: Any, *, add: bool = False) -> None:
    """Set ``key`` (``+key`` when ``add``) on a composed ``cfg`` as Hydra would, or raise the clear
    error: a key the config does not have (with the closest names), or a value of the wrong type.

    A key may index an existing list (``task.targets.0.column``); a value set in a list's item is
    typed like the value it replaces, as a plugin section's keys are."""
    found = _exists(cfg, key)
    if not found and not add:
        raise TouchlabError(f"{key}: not a key of the {job} config ({_suggest(key, cfg)})")
    if not found and "." not in key:
        raise TouchlabError(f"+{key}: the {job} config has no key {key!r} and no job step would read it "
                            f"({_suggest(key, cfg)})")
    parent, _, leaf = key.rpartition(".")
    node = OmegaConf.select(cfg, parent) if parent else cfg
    in_list = found and _through_list(cfg, key)
    try:
        if found:  # a mapping merges into a mapping, as in Hydra; anything else replaces the value
            current = OmegaConf.select(cfg, key, throw_on_missing=False, throw_on_resolution_failure=False)
            if in_list:  # typed like the value it replaces
                _typed_like_defaults(OmegaConf.create({"value": _raw(node, leaf)}))["value"] = value
            OmegaConf.update(cfg, key, value, merge=isinstance(current, DictConfig))
        else:  # a new key inside a plugin's section: its constructor accepts or names it
            with open_dict(cfg):
                OmegaConf.update(cfg, key, value, merge=True, force_add=True)
    except (ValidationError, ConfigTypeError):
        default = _raw(node, leaf)
        hint = type(default) if in_list else _hint(OmegaConf.get_type(node), leaf)
        raise TouchlabError(f"{key}={_yaml(value)}: must be {_describe(hint)} "
                            f"(the {job} default is {_yaml(default)})") from None


def _exists(cfg: DictConfig, dotted: str) -> bool:
    """Whether the dotted key is in ``cfg`` (a ``???`` key too); a part may index an existing list (``targets.0``)."""
    *parents, leaf = dotted.split(".")
    node: Any = cfg
    for part in parents:
        if isinstance(node, ListConfig):
            if _index_of(node, part) is None:
                return False
            node = node[int(part)]
            continue
        if not isinstance(node, DictConfig) or part not in node.keys() or OmegaConf.is_missing(node, part):
            return False
        node = node[part]
    if isinstance(node, ListConfig):
        return _index_of(node, leaf) is not None
    return isinstance(node, DictConfig) and leaf in node.keys()


def _index_of(items: ListConfig, part: str) -> int | None:
    """``part`` as an index of ``items`` when it is one (digits, below the length), else None."""
    return int(part) if part.isdigit() and int(part) < len(items) else None


def _through_list(cfg: DictConfig, dotted: str) -> bool:
    """Whether the key indexes a list on its way (``task.targets.0.column``, ``model.conv_channels.0``)."""
    parts = dotted.split(".")
    return any(isinstance(OmegaConf.select(cfg, ".".join(parts[:k])), ListConfig) for k in range(1, len(parts)))


def _raw(node: Any, leaf: str) -> Any:
    """The unresolved value of ``leaf`` in a mapping or (as an index) a list."""
    raw = OmegaConf.to_container(node, resolve=False)
    return raw[int(leaf)] if isinstance(node, ListConfig) else raw[leaf]


def _hint(schema: Any, key: str) -> Any:
    """The declared type of the dataclass ``schema``'s field ``key``, else Any."""
    return typing.get_type_hints(schema).get(key, Any) if dataclasses.is_dataclass(schema) else Any


def _describe(hint: Any) -> str:
    """A type as the error says what the value must be."""
    args = [a for a in typing.get_args(hint) if a is not type(None)]
    if typing.get_origin(hint) is typing.Union and len(args) == 1:
        return f"{_describe(args[0])} or null"
    origin = typing.get_origin(hint) or hint
    words = {bool: "true or false", int: "an integer", float: "a number", str: "a string",
             list: "a list, e.g. [1, 2]", dict: "a mapping, e.g. {a: 1}"}
    return words.get(origin, "a mapping" if dataclasses.is_dataclass(origin) else "another value")


def did_you_mean(name: str, candidates: typing.Iterable[str]) -> str:
    """``'did you mean NAME? '`` for the candidate closest to a mistyped name; '' when none is close."""
    close = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.6)
    return f"did you mean {close[0]}? " if close else ""


def _suggest(key: str, cfg: DictConfig) -> str:
    """'did you mean …' from the keys at the same level (at the top, the config groups too), or the list of keys."""
    parent, _, leaf = key.rpartition(".")
    found = not parent or _exists(cfg, parent)
    node = OmegaConf.select(cfg, parent) if parent and found else cfg
    parts = key.split(".")
    for k in range(1, len(parts)):  # a bad index: the list's length
        items = OmegaConf.select(cfg, ".".join(parts[:k])) if _exists(cfg, ".".join(parts[:k])) else None
        if isinstance(items, ListConfig) and _index_of(items, parts[k]) is None:
            return f"{'.'.join(parts[:k])} is a list of {len(items)}: its indices are 0 to {len(items) - 1}"
    if parent and found and not isinstance(node, DictConfig):
        return f"{parent} is a single value, not a mapping"
    keys = sorted(str(k) for k in node.keys()) if isinstance(node, DictConfig) else sorted(cfg.keys())
    groups = [] if parent else sorted(set(config_groups()) - set(keys))
    close = difflib.get_close_matches(leaf, keys + groups, n=3, cutoff=0.6)
    prefix = f"{parent}." if parent and found else ""
    if close:
        return "did you mean " + " or ".join(f"{prefix}{c}" for c in close) + "?"
    return f"its keys{' under ' + parent if prefix else ''} are: {', '.join(keys)}"


def _yaml(value: Any) -> str:
    """A value as it is written on the command line (true, null, 'text', [1, 2])."""
    if isinstance(value, str):
        return repr(value)
    return json.dumps(value)
