# touchlab reproduce: the paper's whole protocol on the default simulation, every step a child
# MLflow run under one parent. `preset=quick` is a smaller first try.
defaults:
  - schema_reproduce          # the typed keys of the job and their ranges (src/touchlab/schema.py)
  - base
  - preset: paper
  - task: edge_2d        # what is predicted (conf/task): targets, central band, ranges
  - override hydra/launcher: joblib
  - override hydra/sweeper: touchlab   # composes only the first job: the CLI checked them all (docs/design.md)
  - _self_
hydra:
  job:
    name: reproduce
tracking:
  experiment: reproduce
workdir: ${paths.outputs}/reproduce/${preset.name}   # datasets (reused by a re-run), models, reports
overrides: []      # extra overrides given to every collect, train, evaluate and follow step (e.g. ["sensor=tactip_331"]; not the report)
follow_jobs: auto  # follow runs at a time through the follow job's Hydra launcher (auto = one per core; 1 = one after another)
device: auto       # evaluate and follow predict on: auto (cuda if torch sees a GPU, else cpu) | cpu | cuda | cuda:N
precision: 32      # 32 | bf16-mixed | 16-mixed: training (Lightning's precision) and prediction (torch.autocast)
seed: 0            # every step's seed (collections, trainings, ensemble members, follows) is derived from this one
deterministic: true  # train every model deterministically (train's deterministic=true: one intra-op thread),
                     # so the same seed gives the same tables on the same machine
retrain: false     # true: train every model again, even one whose config and dataset are unchanged since it was trained
