"""What the jobs that change a trained model share (``adapt``, ``correct``): the dataset they read, and the
changed model written with its source file's option and tracked against the source."""
from __future__ import annotations

from pathlib import Path
from typing import Any

from touchlab.errors import TouchlabError
from touchlab.model.base import EdgePoseModel
from touchlab.model.store import save_like
from touchlab.tracking import run_dir

FILE = "model.pt"


def existing_dataset(path: Any, what: str) -> Path:
    """``path`` (the job's ``path`` key) as an existing file, or an error naming what the dataset should hold."""
    found = Path(str(path)).expanduser()
    if not found.is_file():
        raise TouchlabError(f"path={path} does not exist; give a dataset of {what}")
    return found


def run_name(job: str, source: str, data: Path) -> str:
    """The MLflow run name of ``job`` changing the model at ``source`` with the dataset ``data``."""
    return f"{job}-{Path(source).parent.name}-{data.stem}"


def save_changed(model: EdgePoseModel, source: str, metrics: dict[str, float], mlrun: Any) -> Path:
    """Write ``model``, changed after loading it from ``source``, as ``model.pt`` in the run folder with
    ``source``'s option; on the MLflow run ``mlrun`` (None: untracked) tag the source and log ``metrics``
    and the file."""
    out = run_dir()
    out.mkdir(parents=True, exist_ok=True)
    path = save_like(model, source, out / FILE)
    if mlrun is not None:
        import mlflow

        mlflow.set_tag("touchlab.source_model", source)
        mlflow.log_metrics(metrics)
        mlflow.log_artifact(str(path), artifact_path="model")
    return path
