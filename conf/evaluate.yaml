# touchlab evaluate: a trained model on a separate test dataset (paper §IV-A, Figs 5-6).
defaults:
  - schema_evaluate          # the typed keys of the job and their ranges (src/touchlab/schema.py)
  - base
  - task: edge_2d        # what is predicted (conf/task): targets, central band, ranges
  - override hydra/launcher: joblib
  - override hydra/sweeper: touchlab   # composes only the first job: the CLI checked them all (docs/design.md)
  - _self_
hydra:
  job:
    name: evaluate
tracking:
  experiment: evaluate
model_path: ???              # model.pt from `touchlab train` or runs:/RUN_ID/model/model.pt; a list [A.pt,B.pt] evaluates their mean
translator_path: null        # a translator.pt from `touchlab translate`: each image is translated (real -> sim) before the model
dataset: test
datasets_dir: ${paths.outputs}/datasets
path: null                   # explicit test .h5 (overrides dataset/datasets_dir)
central_band_mm: ${task.central.max_abs}   # |true central target| <= this is the central band (edge_2d: |r| <= 3 mm, the paper's)
moving_average_points: 500   # the paper's Fig. 6 red curve
batch_size: 512
device: auto                 # auto (cuda if torch sees a GPU, else cpu) | cpu | cuda | cuda:N
precision: 32                # 32 | bf16-mixed | 16-mixed: the network's forward pass under torch.autocast
label: null                  # a name for this evaluation in MLflow (default: model + dataset)
