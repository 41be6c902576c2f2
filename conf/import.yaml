# touchlab import: a published dataset in the Bristol tactile tools' layout (images/image_N.png +
# targets.csv with sensor_image, pose_1 … pose_6 in mm / degrees) → a touchlab HDF5 dataset that
# `touchlab train dataset=NAME` reads, with no code.
defaults:
  - base
  - override hydra/launcher: joblib
  - override hydra/sweeper: touchlab   # checks only the first job's config (README: Sweeps)
  - _self_
hydra:
  job:
    name: import
tracking:
  experiment: import
folder: ???                 # the folder holding images/ and targets.csv
dataset: imported           # written to <datasets_dir>/<dataset>.h5
datasets_dir: ${paths.outputs}/datasets
r_column: pose_2            # targets.csv column that is the radial offset r (mm)
theta_column: pose_6        # column that is the edge angle θ (degrees)
r_sign: 1.0                 # r_mm = r_sign · column + r_offset_mm
r_offset_mm: 0.0
theta_sign: 1.0             # theta_deg = theta_sign · column + theta_offset_deg
theta_offset_deg: 0.0
depth_column: null          # optional column holding the contact depth (mm)
image_size: [128, 128]
object_name: unknown
