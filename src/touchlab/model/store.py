"""Saving and loading trained edge-pose models as one file (option + weights), written atomically.

A ``model.pt`` (format 3) holds only tensors and plain data: ``format``, ``touchlab_version``, the
``option`` that built the model as data (:class:`~touchlab.model.option.PluginOption`: kind, option name,
class, params) and ``state_dict``, what the model learned (a torch model's weights, or the arrays another
model such as ``pin_bayes`` returns from ``state_dict()``, as tensors). It is read with
``torch.load(weights_only=True)``, and the model is rebuilt from its option without Hydra: the class must
be one a registered ``model`` option names and an ``EdgePoseModel`` subclass, checked before it is
called, and params holding Hydra's keys (``_target_``, ...) are refused. So loading a model, also one
fetched from a shared MLflow server (``runs:/``, ``models:/``), never runs code stored in it. Format 1
and 2 files (their ``config`` a model config with its ``_target_``) load through the same checks. A file
that needs unpickling (an older pickled model) is refused; ``touchlab convert-model OLD.pt``
(:mod:`touchlab.model.convert`) rewrites it once. A list of locations loads as one
:class:`~touchlab.model.ensemble.EnsembleModel`.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
from omegaconf import DictConfig

from touchlab import __version__
from touchlab.errors import TouchlabError
from touchlab.files import atomic_open, local_file
from touchlab.model.base import EdgePoseModel
from touchlab.model.ensemble import EnsembleModel
from touchlab.model.model_file import MODEL_FILE_HINT, NotPlainFile, is_pickled_touchlab_model, load_plain
from touchlab.model.option import PluginOption
from touchlab.plugins import option_targets

FORMAT = 3  # 1: a non-torch model was pickled whole ("object"); 2: a plain config with its _target_; 3: the option as data
LEGACY_FORMATS = (1, 2)  # their "config" is a model config with its _target_
CONVERT_COMMAND = "touchlab convert-model"
KIND = "model"  # the plugin kind a model file's option is of


def model_payload(model: EdgePoseModel, model_cfg: DictConfig | Mapping[str, Any]) -> dict[str, Any]:
    """The plain dict a model file holds: format, version, the option that built ``model`` (from its config
    ``model_cfg``, ``_target_`` and params) and what it learned, as tensors (no Python objects)."""
    try:
        option = model_option(model_cfg)
    except TouchlabError as exc:
        raise TouchlabError(f"{type(model).__name__} cannot be saved: {exc}") from None
    return option_payload(option, model.state_dict())


def option_payload(option: PluginOption, state: Mapping[str, Any]) -> dict[str, Any]:
    """A model file's dict from the option that builds the model and what it learned (made tensors)."""
    return {"format": FORMAT, "touchlab_version": __version__, "option": option.record(),
            "state_dict": {k: _tensor(v) for k, v in state.items()}}


def save_model(model: EdgePoseModel, model_cfg: DictConfig | Mapping[str, Any], path: str | Path) -> Path:
    """Write ``model`` with the option config that builds it to ``path`` (temp file + rename)."""
    return _write(model_payload(model, model_cfg), path)


def save_like(model: EdgePoseModel, source: str | Path, path: str | Path) -> Path:
    """Write ``model``, changed after loading it from the model file ``source`` (a path or MLflow URI), to
    ``path`` with ``source``'s option: the same model, other learned state."""
    option = payload_option(read_payload(_local_path(str(source))))
    return _write(option_payload(option, model.state_dict()), path)


def _write(payload: dict[str, Any], path: str | Path) -> Path:
    """A model file's dict written to ``path`` (temp file + rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_open(path, "wb") as fh:
        torch.save(payload, fh)
    return path


def load_model(location: str | Path | Sequence[str | Path]) -> EdgePoseModel:
    """A model saved by :func:`save_model`, from a path or an MLflow artifact URI; ready to predict.

    Several locations (a list, e.g. ``model_path=[A.pt,B.pt]`` on the command line) load as one
    ensemble that predicts the mean of their predictions; a list of one is that model.
    """
    if not isinstance(location, (str, Path)):
        locations = list(location)
        if not locations:
            raise TouchlabError("model_path=[] names no model; give one model.pt or a list of them")
        if len(locations) == 1:
            return load_model(locations[0])
        return EnsembleModel([load_model(loc) for loc in locations])
    path = _local_path(str(location))
    return model_from_payload(read_payload(path), path)


def read_payload(path: Path) -> dict[str, Any]:
    """A model file's dict, read with ``weights_only=True``; a file that is not one, or needs unpickling, is refused."""
    try:
        payload = load_plain(path)
    except NotPlainFile as exc:
        if exc.pickled and is_pickled_touchlab_model(path):
            raise TouchlabError(
                f"model file {path} is an older touchlab model that holds pickled Python objects, which touchlab "
                f"does not load (unpickling can run any code the file's author chose); if you trust where it came "
                f"from, convert it once with `{CONVERT_COMMAND} {path}`") from None
        raise TouchlabError(f"{path} {exc.reason}, so it is not a touchlab model file; {MODEL_FILE_HINT}") from None
    if not isinstance(payload, dict) or not (_is_current(payload) or _is_legacy(payload)):
        raise TouchlabError(f"{path} is a torch file but not a touchlab model file (no model option and weights in "
                            f"it); {MODEL_FILE_HINT}")
    return payload


def model_option(model_cfg: DictConfig | Mapping[str, Any]) -> PluginOption:
    """The option of a model config as composed (``_target_`` and params, e.g. ``cfg.model``) as data."""
    return PluginOption.from_config(KIND, model_cfg)


def payload_option(payload: Mapping[str, Any]) -> PluginOption:
    """The option a model file's dict records (format 3), or its legacy config's (formats 1 and 2)."""
    if payload.get("format") == FORMAT:
        return PluginOption.from_record(KIND, payload["option"])
    return model_option(payload["config"])


def model_from_payload(payload: Mapping[str, Any], path: str | Path = "the model file") -> EdgePoseModel:
    """Build the model its option names (the class resolved from the registered options, checked before it is
    called, with plain params) and give it the saved weights (or arrays)."""
    source = f"model file {path}"
    try:
        option = payload_option(payload)
    except TouchlabError as exc:
        raise TouchlabError(f"{source} is refused: {exc}") from None
    return rebuild(option, payload.get("state_dict", payload.get("arrays")), source)


def build_model(option: PluginOption) -> EdgePoseModel:
    """A new model of ``option``: its class resolved among the registered model options' ``_target_``s and
    checked to be an EdgePoseModel before it is called with the option's plain params."""
    return option.build(option_targets(KIND), EdgePoseModel)


def rebuild(option: PluginOption, state: Any, source: str) -> EdgePoseModel:
    """The model ``option`` builds, given its saved ``state`` (tensors by name), ready to predict; anything
    wrong is one error naming ``source`` (e.g. "model file PATH")."""
    try:
        model = build_model(option)
    except TouchlabError as exc:
        raise TouchlabError(f"{source} is refused: {exc}") from None
    if not isinstance(state, Mapping) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise TouchlabError(f"{source} is refused: its state_dict is not a dict of tensors")
    try:
        model.restore(state)
    except Exception as exc:  # noqa: BLE001 - a missing or misshapen weight, whatever the model raised
        raise TouchlabError(f"{source} is refused: its weights do not fit the model its option builds "
                            f"({type(exc).__name__}: {(str(exc).strip().splitlines() or [''])[0][:200]})") from None
    return model


def _is_current(payload: dict) -> bool:
    return payload.get("format") == FORMAT and "option" in payload and "state_dict" in payload


def _is_legacy(payload: dict) -> bool:
    return payload.get("format") in LEGACY_FORMATS and "config" in payload and (
        "state_dict" in payload or "arrays" in payload)


def _tensor(value: Any) -> torch.Tensor:
    """A learned value as a CPU tensor: torch tensors detached, arrays converted."""
    if isinstance(value, torch.Tensor):
        return value.detach().cpu()
    return torch.from_numpy(np.ascontiguousarray(value))


def _local_path(location: str) -> Path:
    return local_file(location, "model_path", "give the model.pt a `touchlab train` run wrote (printed at its end) "
                      "or an MLflow URI runs:/RUN_ID/model/model.pt")
