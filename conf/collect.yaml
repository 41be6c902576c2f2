# touchlab collect: random taps on an object's edge → one HDF5 dataset (paper §III-C).
# The same dataset path resumes a killed collection where it stopped.
defaults:
  - base
  - object: disk
  - robot: sim
  - sensor: tactip_sim
  - motion: tap
  - task: edge_2d        # what is predicted (conf/task): targets, central band, ranges
  - override hydra/launcher: joblib
  - override hydra/sweeper: touchlab   # checks only the first job's config (README: Sweeps)
  - _self_
hydra:
  job:
    name: collect
tracking:
  experiment: collect
dataset: train                # name; the file is <datasets_dir>/<dataset>.h5 unless `path` is set
datasets_dir: ${paths.outputs}/datasets
path: null                    # explicit .h5 path (overrides dataset/datasets_dir)
taps: 2000
frames_kept: 7                # frames around the peak (largest RMS change from the first frame)
r_range_mm: [-6.0, 9.0]       # radial offset, + = off the object
theta_range_deg: [-45.0, 45.0]
tilt_jitter_deg: 1.0          # roll and pitch each ~ U(-j, +j): the paper's yaw/pitch jitter
contour_angle_deg: 90.0       # collect at the contour point whose outward normal points this way (90 = 12 o'clock)
resume: true                  # continue an incomplete dataset at the same path
overwrite: false              # replace an existing dataset instead (its taps are lost)
preview_taps: 8               # taps drawn in the preview figure
sensor_randomization: null    # domain randomisation: {sensor key: [low, high]}, each tap's constants drawn uniformly,
                              # e.g. {membrane_sigma_mm: [1.3, 2.4], drape_length_mm: [0.5, 2.5]} (docs/findings/sensor_fidelity.md)
