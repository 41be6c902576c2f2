# touchlab adapt: re-estimate a trained network's batch-norm statistics on another sensor's images, with no
# label read and no weight trained (AdaBN), e.g. a sim-trained model on a real TacTip's unlabelled taps.
#   touchlab adapt model_path=<sim model.pt> path=outputs/datasets/real_surface_train.h5
# Writes model.pt (the same network, the new statistics) in the run folder; `touchlab evaluate`,
# `follow` and the transfer benchmark (`levers=[adapt,...]`) take it like any model.
defaults:
  - schema_adapt           # the typed keys of the job and their ranges (src/touchlab/schema.py)
  - base
  - override hydra/launcher: joblib
  - override hydra/sweeper: touchlab   # composes only the first job: the CLI checked them all (docs/design.md)
  - _self_
hydra:
  job:
    name: adapt
tracking:
  experiment: adapt
model_path: ???            # the trained model (a model.pt or runs:/ URI) whose statistics are re-estimated
path: ???                  # a dataset (.h5) of the new sensor's images: every frame of every tap, labels unread
taps: null                 # only the first N taps of path (null: all)
batch_size: 256            # images per forward pass; the statistics are the mean over the passes
threads: null              # torch intra-op threads (null = all cores)
