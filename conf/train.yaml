# touchlab train: an edge-pose model on a collected dataset (paper §III-B), tracked in MLflow.
defaults:
  - schema_train          # the typed keys of the job and their ranges (src/touchlab/schema.py)
  - base
  - model: cnn_a
  - task: edge_2d        # what is predicted (conf/task): targets, central band, ranges
  - recipe: fast         # conf/recipe: max_epochs, patience, batch_size, lr, decay, lr_schedule
                         # (fast = the default; paper_2019 = the paper's exact recipe)
  - override hydra/launcher: joblib
  - override hydra/sweeper: touchlab   # composes only the first job: the CLI checked them all (docs/design.md)
  - _self_
hydra:
  job:
    name: train
tracking:
  experiment: train
dataset: train
datasets_dir: ${paths.outputs}/datasets
path: null                 # explicit training .h5 (overrides dataset/datasets_dir)
val_fraction: 0.2          # 2000 taps → 1600 train / 400 validation, all frames of a tap on one side
# max_epochs, patience (early stopping on validation loss), batch_size, lr (Adam), decay (Keras semantics:
# lr / (1 + decay · iterations)) and lr_schedule (keras_decay | onecycle | cosine, the last two over all
# of max_epochs) come from the recipe group; any of them can still be overridden (`max_epochs=8`).
train_fraction: 1.0        # a seeded random part of the training taps (after the val_fraction split)
init_from: null            # a model.pt (or runs:/ URI) of the same model and task to start from (fine-tuning);
                           # its output scaling is kept
shift_augmentation: null   # fraction of the image (0.02 = the paper's 0–2 %); null = the model's default (on for cnn_b)
ema_decay: null            # e.g. 0.999: keep an exponential moving average of the weights (validated, saved)
accelerator: auto          # CPU here, GPU when present
precision: 32              # 32 | bf16-mixed | 16-mixed: Lightning's Trainer precision; bf16-mixed is ~2x the
                           # training steps/s on a CPU with AMX (docs/results/training_recipe.md; accuracy unmeasured)
threads: null              # torch intra-op threads (null = all cores; 1 with deterministic=true)
deterministic: false       # true: bit-identical weights for the same data, seed and machine (deterministic
                           # torch algorithms, seeded shuffling, a fixed thread count)
log_mlflow_model: true     # also log the best model as an MLflow pytorch model
resume: false              # true: checkpoint into checkpoint_dir and continue a killed training from its
                           # last.ckpt in the same MLflow run (rerun with the same overrides); the folder
                           # is removed once the training completes
checkpoint_dir: ${paths.outputs}/checkpoints/${model.name}-${task.name}-${dataset}   # used when resume=true
