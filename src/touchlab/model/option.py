"""A plugin option as plain data (kind, option name, class, params) and the one safe way to build it again.

A model file or training checkpoint records the option that built its model this way (kind ``model``).
Building it again (:func:`touchlab.model.store.build_model`) resolves the class only among the
``_target_``s of the kind's registered options (packaged, the user's config folder's, plugin-stored),
checks it subclasses the kind's base class before calling anything, refuses Hydra's special keys anywhere
in the params, and calls the class with the params itself (no Hydra ``instantiate``): nothing a file says
is imported or called unless a registered option names it. Nothing here depends on what the kind is.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from omegaconf import DictConfig, OmegaConf

from touchlab.errors import TouchlabError

#: Keys Hydra's ``instantiate`` acts on; a recorded option holds none of them in its params.
HYDRA_KEYS = ("_target_", "_args_", "_partial_", "_convert_", "_recursive_")
PLAIN = (str, int, float, bool, type(None))
RECORD_KEYS = {"kind", "name", "class", "params"}


@dataclass(frozen=True)
class PluginOption:
    """An option of plugin ``kind``: its ``name``, its class (``target``: the option's ``_target_``,
    "module.Class") and ``params``, the plain keyword arguments the class is called with."""

    kind: str
    name: str
    target: str
    params: dict[str, Any]

    def __post_init__(self) -> None:
        if not isinstance(self.target, str) or not self.target:
            raise TouchlabError(f"the {self.kind}'s class must be a '_target_' string (module.Class), "
                                f"got {self.target!r}")
        check_plain(self.params, "params")

    @classmethod
    def from_config(cls, kind: str, config: Mapping[str, Any] | DictConfig) -> PluginOption:
        """The option of a ``kind`` config as composed (its ``_target_`` beside its params), e.g. ``cfg.model``."""
        if isinstance(config, DictConfig):
            config = OmegaConf.to_container(config, resolve=True)
        if not isinstance(config, Mapping) or not isinstance(config.get("_target_"), str):
            raise TouchlabError(f"the {kind} config has no _target_ naming its class (an option's config, "
                                f"conf/{kind}/*.yaml, has one)")
        params = {k: v for k, v in config.items() if k != "_target_"}
        return cls(kind, str(params.get("name", "")), config["_target_"], params)

    @classmethod
    def from_record(cls, kind: str, record: Any) -> PluginOption:
        """The ``kind`` option a file recorded (what :meth:`record` wrote), its layout checked."""
        if not isinstance(record, Mapping) or set(record) != RECORD_KEYS:
            raise TouchlabError("the option record is not {kind, name, class, params}")
        if record["kind"] != kind:
            raise TouchlabError(f"the option is of kind {record['kind']!r}, not {kind!r}")
        if not isinstance(record["name"], str) or not isinstance(record["params"], dict):
            raise TouchlabError("the option's name must be a string and its params a dict")
        return cls(kind, record["name"], record["class"], record["params"])

    def record(self) -> dict[str, Any]:
        """What a file holds: ``{kind, name, class, params}``, plain values only."""
        return {"kind": self.kind, "name": self.name, "class": self.target, "params": self.params}

    def resolve(self, registered: Mapping[str, Sequence[str]], base: type) -> type:
        """The class, if a ``registered`` option names it (class -> the options naming it, as
        :func:`touchlab.plugins.option_targets` lists them) and it subclasses ``base``; nothing is built."""
        from hydra.utils import get_class

        if self.target not in registered:
            raise TouchlabError(
                f"class {self.target} is not the _target_ of any registered {self.kind} option (registered: "
                f"{', '.join(sorted(registered))}); a {self.kind} of your own loads once its option is a YAML in "
                f"{self.kind}/ of your config folder or of a plugin")
        try:
            found = get_class(self.target)
        except Exception as exc:  # noqa: BLE001 - whatever stops the import is the reason shown
            raise TouchlabError(f"class {self.target} ({self.kind}={registered[self.target][0]}) cannot be "
                                f"imported: {type(exc).__name__}: {exc}") from None
        if not issubclass(found, base):
            raise TouchlabError(f"class {self.target} is not a {base.__module__}.{base.__name__}")
        return found

    def build(self, registered: Mapping[str, Sequence[str]], base: type) -> Any:
        """A new object of this option: its class (:meth:`resolve`) called with its params."""
        found = self.resolve(registered, base)
        label = self.name or found.__name__
        try:
            return found(**self.params)
        except TouchlabError as exc:
            raise TouchlabError(f"{self.kind}={label}: {exc}") from None
        except Exception as exc:  # noqa: BLE001 - whatever the constructor raised, named with the option
            raise TouchlabError(f"could not build {self.kind}={label} ({self.target}): "
                                f"{type(exc).__name__}: {exc}") from None


def check_plain(value: Any, where: str) -> None:
    """Plain data only: strings, numbers, booleans, None, lists and string-keyed dicts without Hydra's keys."""
    if isinstance(value, PLAIN):
        return
    if isinstance(value, list | tuple):
        for k, item in enumerate(value):
            check_plain(item, f"{where}[{k}]")
        return
    if isinstance(value, dict):
        for key, item in value.items():
            if key in HYDRA_KEYS:
                raise TouchlabError(f"{where}.{key} is the Hydra key {key}; an option's params are plain values, "
                                    "never something to import or call")
            if not isinstance(key, str):
                raise TouchlabError(f"{where} has a key that is not a string: {key!r}")
            check_plain(item, f"{where}.{key}")
        return
    raise TouchlabError(f"{where} is a {type(value).__name__}, not a plain value (string, number, boolean, "
                        "list or dict)")
