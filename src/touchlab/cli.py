"""The ``touchlab`` command: ``touchlab JOB [hydra overrides...]`` and ``touchlab plugins``."""
from __future__ import annotations

import gc
import importlib
import signal
import sys

from touchlab.config import JOB_MODULES, JOBS, check_overrides, did_you_mean, user_searchpath_override
from touchlab.config_dirs import CONF_DIR, USER_CONF_DEFAULT, USER_CONF_ENV
from touchlab import interrupts
from touchlab.errors import TouchlabError

USAGE = f"""usage: touchlab JOB [key=value ...] [-m]   (Hydra overrides; -m runs a multirun sweep)
       touchlab plugins                       (installed plugins and every config option)
       touchlab convert-model OLD.pt [NEW.pt] (rewrite an older, pickled model file in the safe format)
       touchlab ui [port=N]                   (the MLflow UI on the jobs' store; prints each runs table's link)

jobs: {', '.join(JOBS)}
configs: {CONF_DIR}
your own options (new <group>/<name>.yaml files): --config-dir DIR, ${USER_CONF_ENV}=DIR or ./{USER_CONF_DEFAULT}
"""


def _is_multirun(argv: list[str]) -> bool:
    return "-m" in argv or "--multirun" in argv


def run_job(job: str, argv: list[str]) -> int:
    """Run one job as a Hydra app, turning ``TouchlabError`` into one clear line and exit code 2."""
    import hydra

    from touchlab.plugins import load_plugins

    load_plugins()
    multirun = _is_multirun(argv)
    started: dict = {}  # the running job's config and run folder, for the line a stop prints

    @hydra.main(config_path=str(CONF_DIR), config_name=job, version_base="1.3")
    def _app(cfg):  # noqa: ANN001 - Hydra passes a DictConfig
        gc.unfreeze()  # what an earlier job in this process froze is collectable again
        started.update(cfg=cfg, folder=_run_folder())
        try:
            check_required(job, cfg)
            if cfg.get("tracking") is not None and cfg.tracking.get("enabled", True):
                from touchlab.tracking import configure

                configure(cfg)  # an unreachable tracking server stops the job here, before any work
            # imported here, not before Hydra starts: a sweep's launching process runs no job itself
            module = importlib.import_module(f"touchlab.jobs.{JOB_MODULES.get(job, job)}")
            return module.run(cfg)
        except TouchlabError as exc:
            if multirun:
                raise
            print(f"touchlab {job}: error: {exc}", file=sys.stderr)
            sys.exit(2)
        except KeyboardInterrupt:
            interrupts.acknowledge()
            raise
        finally:
            _freeze_for_exit()  # in a sweep's worker, this job may be its last

    saved = sys.argv
    sys.argv = [f"touchlab-{job}", *with_overrides(argv, user_searchpath_override(argv))]
    try:
        _app()
    except KeyboardInterrupt:  # Ctrl-C or SIGTERM: the run is KILLED; one line instead of a traceback
        interrupts.acknowledge()
        if multirun:
            from touchlab.sweep import end_stopped_sweeps

            end_stopped_sweeps()
        line = sweep_stop_line(job) if multirun else stop_line(job, started.get("cfg"), started.get("folder"))
        print(line, file=sys.stderr)
        return 128 + interrupts.stop_signal()
    finally:
        sys.argv = saved
        _freeze_for_exit()
    return 0


def with_overrides(argv: list[str], extra: list[str]) -> list[str]:
    """``argv`` with ``extra`` overrides placed beside the given ones, so Hydra's parser reads them as overrides
    whatever flags come before or after (``--cfg job``, ``--info`` with its optional value)."""
    first = next((k for k, arg in enumerate(argv) if not arg.startswith("-") and ("=" in arg or arg.startswith("~"))),
                 0)
    return [*argv[:first], *extra, *argv[first:]]


def _run_folder() -> str | None:
    """The running Hydra job's output folder (None outside a Hydra app)."""
    from hydra.core.hydra_config import HydraConfig

    return str(HydraConfig.get().runtime.output_dir) if HydraConfig.initialized() else None


def stop_line(job: str, cfg, folder: str | None) -> str:  # noqa: ANN001 - a DictConfig or None
    """The one line a stopped job prints: the signal, where its results are, the KILLED run, how to resume."""
    name = signal.Signals(interrupts.stop_signal()).name
    if cfg is None:
        return f"touchlab {job}: stopped by {name} before the job started; nothing was written"
    parts = [f"touchlab {job}: stopped by {name}; what was written so far is kept"
             + (f" (run folder {folder})" if folder else "")]
    killed = interrupts.killed_run()
    parts.append(f"MLflow run {killed[0]} ended KILLED in {killed[1]}" if killed else "no MLflow run had started")
    hint = resume_hint(job, cfg)
    return "; ".join(parts + ([hint] if hint else []))


def sweep_stop_line(job: str) -> str:
    """The one line a stopped sweep prints in its launching process: the signal, where its jobs' results are and
    the parent MLflow run it ended KILLED."""
    name = signal.Signals(interrupts.stop_signal()).name
    line = f"touchlab {job}: the sweep stopped by {name}; what its jobs wrote so far is kept in their run folders"
    killed = interrupts.killed_run()
    return line + (f"; multirun parent MLflow run {killed[0]} ended KILLED in {killed[1]}" if killed else "")


def resume_hint(job: str, cfg) -> str | None:  # noqa: ANN001 - a DictConfig
    """How to carry on after a stop, for the jobs that can (None for those that start over)."""
    if job in ("collect", "import"):
        return "run the same command again to resume where it stopped"
    if job in ("reproduce", "transfer"):
        return "run the same command again to reuse the datasets and models already made"
    if job == "train":
        return ("run the same command again to continue from the last checkpoint" if cfg.get("resume")
                else "a training started with resume=true can continue from its last checkpoint")
    return None


def _freeze_for_exit() -> None:
    """Exempt every live object from the collections Python runs at exit (~0.4 s after a job).

    Called once a job's outputs are written and closed. A sweep's launching process waits for its
    workers to exit, so this is most of a sweep's tail. The next job in the process calls
    ``gc.unfreeze()`` first, so nothing a job leaves stays uncollectable while jobs still run.
    """
    gc.freeze()


def check_required(job: str, cfg) -> None:  # noqa: ANN001 - a DictConfig
    """Keys marked ``???`` in the job's YAML must be given on the command line."""
    from omegaconf import OmegaConf

    missing = sorted(k for k in OmegaConf.missing_keys(cfg) if not k.startswith("hydra"))
    if missing:
        example = " ".join(f"{key}=..." for key in missing)
        raise TouchlabError(f"touchlab {job} needs {', '.join(missing)}: pass {example}")


def check_sweep_servers(job: str, argv: list[str]) -> None:
    """A sweep's MLflow server must answer before any job is launched.

    Hydra turns an error in a multirun callback into a warning and launches every job anyway, so
    the check happens here, before Hydra runs.
    """
    from touchlab.config import tracking_uris
    from touchlab.tracking import check_store

    for uri in tracking_uris(job, argv):
        if uri.startswith(("http://", "https://")):
            check_store(uri)


def take_config_dir(argv: list[str]) -> list[str]:
    """Hydra's ``--config-dir DIR`` (``-cd DIR``) becomes ``$TOUCHLAB_CONF``: the user's config folder for
    the override checks, this job and any process it starts; the rest of ``argv`` is returned."""
    import os
    from pathlib import Path

    rest, given, i = [], None, 0
    while i < len(argv):
        arg = argv[i]
        if arg in ("--config-dir", "-cd") and i + 1 < len(argv):
            given, i = argv[i + 1], i + 2
            continue
        if arg.startswith("--config-dir="):
            given = arg.split("=", 1)[1]
        else:
            rest.append(arg)
        i += 1
    if given is not None:
        if not Path(given).expanduser().is_dir():
            raise TouchlabError(f"--config-dir {given}: no such folder (it holds your own <group>/<option>.yaml files)")
        os.environ[USER_CONF_ENV] = str(Path(given).expanduser().resolve())
    return rest


def main(argv: list[str] | None = None) -> int:
    interrupts.install()  # SIGTERM (a scheduler's time limit, `kill`) unwinds like Ctrl-C
    try:
        argv = take_config_dir(list(sys.argv[1:] if argv is None else argv))
    except TouchlabError as exc:
        print(f"touchlab: error: {exc}", file=sys.stderr)
        return 2
    if not argv or argv[0] in {"-h", "--help", "help"}:
        print(USAGE)
        return 0
    job, rest = argv[0], argv[1:]
    try:
        if job == "convert-model":
            from touchlab.model.convert import main as convert_main

            return convert_main(rest)
        if job == "plugins":
            from touchlab.jobs.plugins import print_plugins

            print_plugins()
            return 0
        if job == "ui":
            from touchlab.jobs.ui import main as ui_main

            return ui_main(rest)
        if job not in JOBS:
            commands = [*JOBS, "plugins", "convert-model", "ui"]
            raise TouchlabError(f"unknown job {job!r}; {did_you_mean(job, commands)}jobs are: {', '.join(commands)}")
        from touchlab.plugins import load_plugins

        load_plugins()
        check_overrides(job, rest)
        if _is_multirun(rest):
            check_sweep_servers(job, rest)
    except TouchlabError as exc:
        print(f"touchlab: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        interrupts.acknowledge()
        print(stop_line(job, None, None), file=sys.stderr)
        return 128 + interrupts.stop_signal()
    return run_job(job, rest)


if __name__ == "__main__":
    sys.exit(main())
