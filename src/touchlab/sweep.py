"""A Hydra multirun as one MLflow parent run with every job a child run.

:class:`MultirunParent` is a Hydra callback (registered under ``hydra.callbacks`` in a job's
config). Before the launcher starts any worker it checks the store and exports a fresh token in
``TOUCHLAB_PARENT_TOKEN``; it then creates the parent run, tagged with the token, in a thread while
the launcher starts the workers (importing MLflow and opening the store take seconds, which the
workers spend on their own imports). A job finds its parent by the token, waiting until it exists
(:func:`touchlab.tracking.multirun_parent`), and :func:`touchlab.tracking.tracked_run` tags its run
as the child. The parent is made before any worker starts, and its id exported in
``TOUCHLAB_PARENT_RUN_ID``, when the store does not exist yet (MLflow's table creation is not safe
against processes opening the same new file at once) and when the launcher's jobs do not inherit
this process's environment (Ray: they look the parent up by its sweep folder). The parent ends
FINISHED when every child finished, FAILED otherwise. Hydra skips ``on_multirun_end`` when a job
raised (its sweeper re-raises the first failure), so an exit handler ends the parent FAILED then,
or KILLED when Ctrl-C or SIGTERM stopped the sweep.
A SIGKILLed sweep runs no handler: the next multirun ends its parent FAILED (its process is gone).
"""
from __future__ import annotations

import atexit
import os
import socket
import sys
import threading
import uuid
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import InterpolationResolutionError

import touchlab.resolvers  # noqa: F401  (registers the tl.abspath resolver the tracking URI uses)
from touchlab import __version__, interrupts
from touchlab.hydra_internal import BASIC_LAUNCHER_MODULE
from touchlab.tracking import (PARENT_RUN_ENV, PARENT_TOKEN_ENV, check_store, ensure_experiment, fail_dead_runs,
                               local_parents, ui_hint)


def end_stopped_sweeps() -> None:
    """End the parent of every sweep this process started and has not ended (KILLED, after Ctrl-C or SIGTERM),
    now rather than at exit, so a stopped sweep's one line can name its KILLED parent."""
    for parent in list(_unended):
        parent._end("FAILED")


class MultirunParent(Callback):
    """Creates the parent run of a multirun and ends it with the children's combined status."""

    def __init__(self, run_name: str | None = None) -> None:
        self.run_name = run_name
        self.run_id: str | None = None
        self.uri: str | None = None
        self.experiment_id: str | None = None
        self._previous_env: str | None = None
        self._creating: threading.Thread | None = None
        self._error: BaseException | None = None

    def __getstate__(self) -> dict[str, Any]:
        """Launchers pickle the callbacks with each job; the creating thread stays in this process."""
        return {**self.__dict__, "_creating": None, "_error": None}

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        if not config.tracking.get("enabled", True):
            return
        self.uri = check_store(str(config.tracking.uri))
        token = uuid.uuid4().hex
        self._previous_env = os.environ.get(PARENT_RUN_ENV)
        os.environ.pop(PARENT_RUN_ENV, None)
        os.environ[PARENT_TOKEN_ENV] = token
        atexit.register(self._end, "FAILED")
        _unended.append(self)
        if _is_fresh_sqlite(self.uri) or not _workers_inherit_environment(config):
            self._create(config, token)  # before any worker starts: see the module's docstring
            os.environ[PARENT_RUN_ENV] = self.run_id  # the workers inherit it
            return
        self._creating = threading.Thread(target=self._create_catching, args=(config, token), name="touchlab-parent-run",
                                          daemon=True)
        self._creating.start()

    def _create_catching(self, config: DictConfig, token: str) -> None:
        try:
            self._create(config, token)
        except BaseException as exc:  # noqa: BLE001 - reported by the main thread when it joins
            self._error = exc

    def _create(self, config: DictConfig, token: str) -> None:
        """Create the parent run (MLflow's import and store opening are most of a sweep's start-up)."""
        import mlflow
        from mlflow.tracking import MlflowClient

        mlflow.set_tracking_uri(self.uri)  # checked by on_multirun_start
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
        run = client.create_run(self.experiment_id, run_name=self.run_name or sweep_name(job, overrides), tags={
            "touchlab.job": "multirun",  # not a run of the job itself: reports of ``job`` runs skip it
            "touchlab.pid": str(os.getpid()),
            "touchlab.host": socket.gethostname(),
            "touchlab.multirun": "true",
            "touchlab.multirun_job": job,
            "touchlab.version": __version__,
            "touchlab.sweep_dir": sweep_dir,
            "touchlab.sweep_token": token,
            "touchlab.overrides": " ".join(overrides)[:5000],
        })
        self.run_id = run.info.run_id
        local_parents[token] = self.run_id  # jobs run in this process (one joblib worker) read it here
        print(f"[touchlab {job}] multirun parent MLflow run {self.run_id} in {self.uri}; "
              f"{ui_hint(self.uri, self.experiment_id, self.run_id)}", file=sys.stderr)

    def _wait_created(self) -> None:
        """Join the thread creating the parent run; its error, if any, is raised here."""
        creating, self._creating = self._creating, None
        if creating is not None:
            creating.join()
        error, self._error = self._error, None
        if error is not None:
            raise error

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        self._end(None)

    def _end(self, status: str | None) -> None:
        """End the parent: ``status`` if given, else FAILED when any child is not FINISHED."""
        if self in _unended:
            _unended.remove(self)
        try:
            self._wait_created()
        finally:
            local_parents.pop(os.environ.pop(PARENT_TOKEN_ENV, ""), None)
        if self.run_id is None:
            return
        from mlflow.tracking import MlflowClient

        run_id, self.run_id = self.run_id, None
        client = MlflowClient(self.uri)
        children = client.search_runs([self.experiment_id], filter_string=f"tags.mlflow.parentRunId = '{run_id}'",
                                      max_results=50000)
        failed = [c for c in children if c.info.status != "FINISHED"]
        final = status or ("FAILED" if failed else "FINISHED")
        if final == "FAILED" and interrupts.requested():
            final = "KILLED"  # stopped by Ctrl-C or SIGTERM, as its children were: not a failure
        client.log_metric(run_id, "children", len(children))
        client.log_metric(run_id, "children_not_finished", len(failed))
        client.set_terminated(run_id, final)
        if self._previous_env is None:
            os.environ.pop(PARENT_RUN_ENV, None)
        else:
            os.environ[PARENT_RUN_ENV] = self._previous_env
        if final == "KILLED":  # the stop's one line (touchlab.cli.sweep_stop_line) names it
            interrupts.note_killed_run(run_id, self.uri)
            return
        print(f"[touchlab] multirun parent {run_id} ({final}): {len(children)} child runs, "
              f"{len(failed)} not finished", file=sys.stderr)


_unended: list[MultirunParent] = []  # parents started in this process and not yet ended


def sweep_name(job: str, overrides: list[str]) -> str:
    """A multirun parent's name, after what it sweeps: ``follow-multirun: object=disk,brick r_init_mm=-2,3``."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    parsed = OverridesParser.create().parse_overrides(overrides)
    swept = [o.input_line for o in parsed if o.is_sweep_override() and not o.key_or_group.startswith("hydra")]
    return f"{job}-multirun" + (f": {' '.join(swept)}" if swept else "")


def _is_fresh_sqlite(uri: str) -> bool:
    """A local SQLite store that does not exist yet (its tables must be made before workers open it)."""
    return uri.startswith("sqlite:///") and not Path(uri.removeprefix("sqlite:///")).is_file()


# Launchers whose jobs inherit the launching process's environment (and so the sweep token), or run in it.
ENVIRONMENT_PASSING_LAUNCHERS = ("hydra_plugins.hydra_joblib_launcher.", "hydra_plugins.hydra_submitit_launcher.",
                                 BASIC_LAUNCHER_MODULE)


def _workers_inherit_environment(config: DictConfig) -> bool:
    """Whether the sweep's jobs see the token (Ray workers on other nodes do not: they need the parent first)."""
    target = str(OmegaConf.select(config, "hydra.launcher._target_") or "")
    return target.startswith(ENVIRONMENT_PASSING_LAUNCHERS)
