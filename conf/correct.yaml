# touchlab correct: correct a trained model's readings for a new sensor from a few of its labelled taps, e.g.
# a sim-trained model on 200 real TacTip taps. A polynomial from the model's readings to the labels is fitted
# by ridge least squares; its degree is the one of `degrees` with the lowest cross-validated error on those taps.
#   touchlab correct model_path=<sim model.pt> path=outputs/transfer/surface_3d/datasets/real_labelled_200.h5
# Writes model.pt (the same network, its readings corrected) in the run folder; `touchlab evaluate`, `follow`
# and the transfer benchmark (`levers=[correction,...]`) take it like any model.
defaults:
  - schema_correct         # the typed keys of the job and their ranges (src/touchlab/schema.py)
  - base
  - override hydra/launcher: joblib
  - override hydra/sweeper: touchlab   # composes only the first job: the CLI checked them all (docs/design.md)
  - _self_
hydra:
  job:
    name: correct
tracking:
  experiment: correct
model_path: ???            # the trained model (a model.pt or runs:/ URI) whose readings are corrected
path: ???                  # a dataset (.h5) of the new sensor's labelled taps, with the model's task's columns
taps: null                 # only the first N taps of path (null: all)
degrees: [1, 2, 3]         # the polynomial degrees tried; the one with the lowest cross-validated error is kept
folds: 5                   # folds of the labelled taps in the cross-validation
ridge: 1.0e-3              # ridge penalty on every term but the constant (standardised readings)
seed: 0                    # how the taps are dealt into folds
threads: null              # torch intra-op threads (null = all cores)
