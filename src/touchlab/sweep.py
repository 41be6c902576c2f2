"""A Hydra multirun as one MLflow parent run with every job a child run.

:class:`MultirunParent` is a Hydra callback (registered under ``hydra.callbacks`` in a job's
config). Before the launcher starts any worker it creates the parent run and exports its id in
``TOUCHLAB_PARENT_RUN_ID``; the joblib (loky) workers are spawned afterwards, inherit the variable,
and :func:`touchlab.tracking.tracked_run` tags each job's run as its child. The parent ends
FINISHED when every child finished, FAILED otherwise. Hydra skips ``on_multirun_end`` when a job
raised (its sweeper re-raises the first failure), so an exit handler ends the parent FAILED then.
A SIGKILLed sweep runs no handler: the next multirun ends its parent FAILED (its process is gone).
"""
from __future__ import annotations

import atexit
import os
import socket
import sys
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import InterpolationResolutionError

import touchlab.config  # noqa: F401  (registers the tl.abspath resolver the tracking URI uses)
from touchlab import __version__
from touchlab.tracking import PARENT_RUN_ENV, configure, ensure_experiment, fail_dead_runs


class MultirunParent(Callback):
    """Creates the parent run of a multirun and ends it with the children's combined status."""

    def __init__(self, run_name: str | None = None) -> None:
        self.run_name = run_name
        self.run_id: str | None = None
        self.uri: str | None = None
        self.experiment_id: str | None = None
        self._previous_env: str | None = None

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        if not config.tracking.get("enabled", True):
            return
        from mlflow.tracking import MlflowClient

        self.uri = configure(config)
        client = MlflowClient(self.uri)
        name = str(config.tracking.experiment)
        self.experiment_id = ensure_experiment(name, self.uri)
        job = str(config.hydra.job.name)
        overrides = list(OmegaConf.to_container(config.hydra.overrides.task, resolve=False))
        try:  # Hydra caches ${now:...}, so this is the folder the sweeper will use
            sweep_dir = str(config.hydra.sweep.dir)
        except InterpolationResolutionError:
            sweep_dir = ""
        fail_dead_runs(self.experiment_id, "multirun")
        run = client.create_run(self.experiment_id, run_name=self.run_name or f"{job}-multirun", tags={
            "touchlab.job": "multirun",  # not a run of the job itself: reports of ``job`` runs skip it
            "touchlab.pid": str(os.getpid()),
            "touchlab.host": socket.gethostname(),
            "touchlab.multirun": "true",
            "touchlab.multirun_job": job,
            "touchlab.version": __version__,
            "touchlab.sweep_dir": sweep_dir,
            "touchlab.overrides": " ".join(overrides)[:5000],
        })
        self.run_id = run.info.run_id
        self._previous_env = os.environ.get(PARENT_RUN_ENV)
        os.environ[PARENT_RUN_ENV] = self.run_id
        atexit.register(self._end, "FAILED")
        print(f"[touchlab {job}] multirun parent MLflow run {self.run_id} in {self.uri}", file=sys.stderr)

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        self._end(None)

    def _end(self, status: str | None) -> None:
        """End the parent: ``status`` if given, else FAILED when any child is not FINISHED."""
        if self.run_id is None:
            return
        from mlflow.tracking import MlflowClient

        run_id, self.run_id = self.run_id, None
        client = MlflowClient(self.uri)
        children = client.search_runs([self.experiment_id], filter_string=f"tags.mlflow.parentRunId = '{run_id}'",
                                      max_results=50000)
        failed = [c for c in children if c.info.status != "FINISHED"]
        final = status or ("FAILED" if failed else "FINISHED")
        client.log_metric(run_id, "children", len(children))
        client.log_metric(run_id, "children_not_finished", len(failed))
        client.set_terminated(run_id, final)
        if self._previous_env is None:
            os.environ.pop(PARENT_RUN_ENV, None)
        else:
            os.environ[PARENT_RUN_ENV] = self._previous_env
        print(f"[touchlab] multirun parent {run_id} ({final}): {len(children)} child runs, "
              f"{len(failed)} not finished", file=sys.stderr)
