"""Saving and loading a trained translator as one safe file (``translator.pt``), like a model file.

The file is one ``torch.save``d dict of tensors and plain data: ``format``, ``touchlab_version``,
``option`` (kind ``translator``: its name, class and plain params, :class:`~touchlab.model.option.PluginOption`),
``state_dict`` (the weights) and ``trained_on`` (plain notes: the datasets, taps and frame). It is read with
``torch.load(weights_only=True)``; the class must be the ``_target_`` of a registered ``translator`` option
and an :class:`~touchlab.translation.base.ImageTranslator`, both checked before it is called with params
free of Hydra's keys, so a shared translator file never runs code stored in it.
"""
from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import torch
from omegaconf import DictConfig

from touchlab import __version__
from touchlab.errors import TouchlabError
from touchlab.files import atomic_open, local_file
from touchlab.model.model_file import NotPlainFile, load_plain
from touchlab.model.option import PluginOption, check_plain
from touchlab.plugins import option_targets
from touchlab.translation.base import ImageTranslator

KIND = "translator"
FORMAT = 1
FILE_KEYS = {"format", "touchlab_version", "option", "state_dict", "trained_on"}
FILE_HINT = ("a translator file is the translator.pt a `touchlab translate` run writes (printed at its end), or its "
             "MLflow URI runs:/RUN_ID/translator/translator.pt")


def translator_option(config: DictConfig | Mapping[str, Any]) -> PluginOption:
    """The option of a translator config as composed (``_target_`` and params, e.g. ``cfg.translator``) as data."""
    return PluginOption.from_config(KIND, config)


def build_translator(option: PluginOption) -> ImageTranslator:
    """A new translator of ``option``: its class resolved among the registered translator options and checked
    to be an ImageTranslator before it is called with the option's plain params."""
    return option.build(option_targets(KIND), ImageTranslator)


def save_translator(translator: ImageTranslator, option: PluginOption, path: str | Path,
                    trained_on: Mapping[str, Any] | None = None) -> Path:
    """Write ``translator`` (built from ``option``) and plain ``trained_on`` notes to ``path`` (temp file + rename)."""
    trained_on = dict(trained_on or {})
    check_plain(trained_on, "trained_on")
    payload = {"format": FORMAT, "touchlab_version": __version__, "option": option.record(),
               "state_dict": {k: v.detach().cpu() for k, v in translator.state_dict().items()},
               "trained_on": trained_on}
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_open(path, "wb") as fh:
        torch.save(payload, fh)
    return path


def load_translator(location: str | Path) -> ImageTranslator:
    """The translator saved at ``location`` (a path or an MLflow artifact URI), in eval mode on the CPU."""
    path = _local_path(str(location))
    source = f"translator file {path}"
    try:
        payload = load_plain(path)
    except NotPlainFile as exc:
        raise TouchlabError(f"{source} is refused: it {exc.reason}; {FILE_HINT}") from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT or not {"option", "state_dict"} <= set(payload):
        raise TouchlabError(f"{path} is a torch file but not a touchlab translator file (no translator option and "
                            f"weights in it); {FILE_HINT}")
    try:
        translator = build_translator(PluginOption.from_record(KIND, payload["option"]))
    except TouchlabError as exc:
        raise TouchlabError(f"{source} is refused: {exc}") from None
    state = payload["state_dict"]
    if not isinstance(state, Mapping) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise TouchlabError(f"{source} is refused: its state_dict is not a dict of tensors")
    try:
        translator.restore(state)
    except Exception as exc:  # noqa: BLE001 - a missing or misshapen weight, whatever torch raised
        raise TouchlabError(f"{source} is refused: its weights do not fit the translator its option builds "
                            f"({type(exc).__name__}: {(str(exc).strip().splitlines() or [''])[0][:200]})") from None
    return translator


def _local_path(location: str) -> Path:
    return local_file(location, "translator_path", "give the translator.pt a `touchlab translate` run wrote "
                      "(printed at its end) or runs:/RUN_ID/translator/translator.pt")
