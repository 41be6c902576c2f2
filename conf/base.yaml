# @package _global_
# Settings every job shares: where outputs go, where runs are tracked, Hydra's run folders.
paths:
  # Everything a job writes lands under here (git-ignored). Override with TOUCHLAB_OUTPUTS.
  outputs: ${tl.abspath:${oc.env:TOUCHLAB_OUTPUTS,outputs}}
tracking:
  # A local SQLite store by default (no server); point at a team server with
  # tracking.uri=http://host:5000 or MLFLOW_TRACKING_URI.
  uri: ${oc.env:MLFLOW_TRACKING_URI,sqlite:///${paths.outputs}/mlflow.db}
  experiment: touchlab
  enabled: true
seed: 0
hydra:
  run:
    dir: ${paths.outputs}/runs/${hydra.job.name}/${now:%Y-%m-%d_%H-%M-%S_%f}
  sweep:
    dir: ${paths.outputs}/multirun/${hydra.job.name}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  # A multirun's launcher: joblib (every job config sets it) runs one job per local core
  # (hydra.launcher.n_jobs=N to change); hydra/launcher=submitit_slurm or ray for clusters (README).
  callbacks:
    multirun_parent:          # a multirun's jobs become child runs of one MLflow parent run
      _target_: touchlab.sweep.MultirunParent
  job:
    chdir: false
