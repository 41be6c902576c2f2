# @package _global_
# The recipe that trains a real TacTip surface_3d model (docs/results/real_tactip_surface_3d.md):
#   touchlab train +experiment=real_surface_3d path=outputs/datasets/real_surface_train.h5
# cnn_real (16-32-32-64-64 conv, dense 256), Adam at lr 2e-3 with a one-cycle schedule over max_epochs,
# ±2 px random shifts, 10 % of the training file held out for checkpoint selection.
defaults:
  - override /model: cnn_real
  - override /task: surface_3d
lr: 2.0e-3
lr_schedule: onecycle
max_epochs: 25
patience: 25                 # one-cycle: the validation loss is noisy at the peak lr; keep the best epoch
batch_size: 32
shift_augmentation: 0.016    # ±2 px of 128
val_fraction: 0.1
