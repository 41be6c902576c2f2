"""Saving and loading trained edge-pose models as one file (config + weights), written atomically.

A ``model.pt`` holds only tensors and plain containers: the model's config as a plain dict and its
weights (a torch model's state dict, or the arrays another model such as ``pin_bayes`` returns from
``state_dict()``). It is read with ``torch.load(weights_only=True)``, so loading a model, also one
fetched from a shared MLflow server (``runs:/``, ``models:/``), never runs code stored in it. A file
that needs unpickling (written before this format) is refused; ``touchlab convert-model OLD.pt``
(:mod:`touchlab.model.convert`) rewrites it once. A list of locations loads as one
:class:`~touchlab.model.ensemble.EnsembleModel`.
"""
from __future__ import annotations

import pickle
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf

from touchlab import __version__
from touchlab.errors import TouchlabError
from touchlab.files import atomic_open
from touchlab.model.base import EdgePoseModel

FORMAT = 2  # 1: a non-torch model was pickled whole ("object"); 2: tensors and plain containers only
CONVERT_COMMAND = "touchlab convert-model"


def model_payload(model: EdgePoseModel, model_cfg: DictConfig | dict) -> dict[str, Any]:
    """The plain dict a model file holds: format, version, config and tensors (no Python objects)."""
    cfg = OmegaConf.to_container(model_cfg, resolve=True) if isinstance(model_cfg, DictConfig) else dict(model_cfg)
    payload: dict[str, Any] = {"format": FORMAT, "touchlab_version": __version__, "config": cfg}
    if isinstance(model, torch.nn.Module):
        payload["state_dict"] = {k: v.detach().cpu() for k, v in model.state_dict().items()}
    elif callable(getattr(model, "state_dict", None)):
        payload["arrays"] = {k: torch.from_numpy(np.ascontiguousarray(v)) for k, v in model.state_dict().items()}
    else:
        raise TouchlabError(f"{type(model).__name__} cannot be saved: a model that is not a torch module must have "
                            "state_dict() (its fitted arrays) and load_state_dict(arrays)")
    return payload


def save_model(model: EdgePoseModel, model_cfg: DictConfig | dict, path: str | Path) -> Path:
    """Write ``model`` with the config that builds it to ``path`` (temp file + rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = model_payload(model, model_cfg)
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
        from touchlab.model.ensemble import EnsembleModel

        return EnsembleModel([load_model(loc) for loc in locations])
    return _load_one(str(location))


def read_payload(path: Path) -> dict[str, Any]:
    """A model file's dict, read with ``weights_only=True``; one that needs unpickling is refused."""
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError:
        raise TouchlabError(
            f"model file {path} holds pickled Python objects, which touchlab does not load (unpickling can run "
            f"any code the file's author chose); if you trust where it came from, convert it once with "
            f"`{CONVERT_COMMAND} {path}`") from None
    except Exception as exc:
        raise TouchlabError(f"model file {path} could not be read ({exc}); is it a touchlab model.pt?") from None
    if not isinstance(payload, dict) or payload.get("format") not in (1, FORMAT) or "config" not in payload:
        raise TouchlabError(f"model file {path} is not a touchlab model (format {FORMAT})")
    return payload


def model_from_payload(payload: dict[str, Any]) -> EdgePoseModel:
    """Build the model its config names and give it the saved weights (or arrays)."""
    from touchlab.plugins import build_kind

    model = build_kind("model", payload["config"])
    if "arrays" in payload:
        model.load_state_dict({k: v.numpy() for k, v in payload["arrays"].items()})
    else:
        model.load_state_dict(payload["state_dict"])
        model.eval()
    return model


def _load_one(location: str) -> EdgePoseModel:
    return model_from_payload(read_payload(_local_path(location)))


def _local_path(location: str) -> Path:
    if location.startswith(("runs:/", "models:/", "mlflow-artifacts:/")):
        import mlflow

        return Path(mlflow.artifacts.download_artifacts(location))
    path = Path(location).expanduser()
    if not path.is_file():
        raise TouchlabError(f"model_path={location} does not exist; give the model.pt a `touchlab train` run wrote "
                            "(printed at its end) or an MLflow URI runs:/RUN_ID/model/model.pt")
    return path
