"""Saving and loading trained edge-pose models as one file (config + weights), written atomically.

A torch model is rebuilt from its config and given its state dict; any other model (``pin_bayes``)
is pickled whole. ``runs:/`` and ``models:/`` MLflow URIs are downloaded first. A list of locations
loads as one :class:`~touchlab.model.ensemble.EnsembleModel`.
"""
from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import torch
from omegaconf import DictConfig, OmegaConf

from touchlab import __version__
from touchlab.errors import TouchlabError
from touchlab.files import atomic_open
from touchlab.model.base import EdgePoseModel

FORMAT = 1


def save_model(model: EdgePoseModel, model_cfg: DictConfig | dict, path: str | Path) -> Path:
    """Write ``model`` with the config that builds it to ``path`` (temp file + rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    cfg = OmegaConf.to_container(model_cfg, resolve=True) if isinstance(model_cfg, DictConfig) else dict(model_cfg)
    payload = {"format": FORMAT, "touchlab_version": __version__, "config": cfg}
    if isinstance(model, torch.nn.Module):
        payload["state_dict"] = {k: v.detach().cpu() for k, v in model.state_dict().items()}
    else:
        payload["object"] = model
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


def _load_one(location: str) -> EdgePoseModel:
    from touchlab.plugins import build_kind

    path = _local_path(location)
    try:
        payload = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as exc:
        raise TouchlabError(f"model file {path} could not be read ({exc}); is it a touchlab model.pt?") from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise TouchlabError(f"model file {path} is not a touchlab model (format {FORMAT})")
    if "object" in payload:
        return payload["object"]
    model = build_kind("model", payload["config"])
    model.load_state_dict(payload["state_dict"])
    model.eval()
    return model


def _local_path(location: str) -> Path:
    if location.startswith(("runs:/", "models:/", "mlflow-artifacts:/")):
        import mlflow

        return Path(mlflow.artifacts.download_artifacts(location))
    path = Path(location).expanduser()
    if not path.is_file():
        raise TouchlabError(f"model_path={location} does not exist; give the model.pt a `touchlab train` run wrote "
                            "(printed at its end) or an MLflow URI runs:/RUN_ID/model/model.pt")
    return path
