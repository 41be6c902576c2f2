# touchlab report: tables and figures from tracked MLflow runs (Table 1 layout for follow runs,
# or any comparison of runs grouped by config values).
defaults:
  - schema_report          # the typed keys of the job and their ranges (src/touchlab/schema.py)
  - base
  - override hydra/launcher: joblib
  - override hydra/sweeper: touchlab   # composes only the first job: the CLI checked them all (docs/design.md)
  - _self_
hydra:
  job:
    name: report
tracking:
  enabled: false           # a report reads runs; it is not itself a tracked job
experiments: [follow]      # MLflow experiments to read
parent_run: null           # only the children of this run (e.g. a `reproduce` or multirun parent)
job: follow                # runs whose tag touchlab.job is this (null = all)
filter: null               # extra MLflow filter string, e.g. "params.`sensor.name` = 'tactip_331'"
group_by: [row.label]      # params that name a row of the table (first found wins per run)
metrics: [completed, mae_r_mm, mae_theta_deg, steps, distance_mm]   # names or globs: metrics=[mae_*,central_mae_*] for evaluate runs of any task
figure_artifact: trajectory.png   # per-run image tiled into the figure grid (null = no grid)
out: ${paths.outputs}/reports/${now:%Y-%m-%d_%H-%M-%S}
