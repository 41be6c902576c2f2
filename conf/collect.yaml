# touchlab collect: random taps on an object → one HDF5 dataset (paper §III-C); each tap's pose is drawn
# from the task's collection ranges (conf/task/*.yaml; edge_2d is the paper's protocol).
# The same dataset path resumes a killed collection where it stopped.
defaults:
  - schema_collect          # the typed keys of the job and their ranges (src/touchlab/schema.py)
  - base
  - object: disk
  - robot: sim
  - sensor: tactip_sim
  - motion: tap
  - task: edge_2d        # what is predicted (conf/task): targets, central band, collection ranges
  - override hydra/launcher: joblib
  - override hydra/sweeper: touchlab   # composes only the first job: the CLI checked them all (docs/design.md)
  - _self_
hydra:
  job:
    name: collect
tracking:
  experiment: collect
dataset: train                # name; the file is <datasets_dir>/<dataset>.h5 unless `path` is set
datasets_dir: ${paths.outputs}/datasets
path: null                    # explicit .h5 path (overrides dataset/datasets_dir)
taps: null                    # taps to collect; null: 2000, or with poses_from every tap of that dataset
frames_kept: null             # frames kept per tap, centred on the frame `keep` names; null: 7 (the paper's)
                              # for a task at one depth without shear, else 1 (only the frame at the labelled pose)
keep: null                    # peak: the largest RMS change from the first frame (paper §III-C) |
                              # read: the frame at the tap's labelled pose (bottom of the press, after any shear);
                              # null: peak for a task at one depth without shear, else read
r_range_mm: null              # when set, replaces the task's pose_x range (radial offset, + = off the object)
theta_range_deg: null         # when set, replaces the task's pose_Rz range (edge angle)
tilt_jitter_deg: null         # when set, roll and pitch each ~ U(-j, +j) instead of the task's pose_Rx/pose_Ry ranges
contour_angle_deg: 90.0       # collect at the contour point whose outward normal points this way (90 = 12 o'clock)
resume: true                  # continue an incomplete dataset at the same path
overwrite: false              # replace an existing dataset instead (its taps are lost)
preview_taps: 8               # taps drawn in the preview figure
preprocess: null              # a real TacTip's image chain on every sim image, e.g. with sensor.image_size=[480,640]:
                              # {crop: [110, 30, 420, 420], threshold: [61, -5], circle_mask_radius: 210, size: [128, 128]}
                              # (crop [x, y, width, height] → adaptive threshold [block, offset] → mask → resize)
sensor_randomization: null    # domain randomisation: {sensor key: [low, high]}, each tap's constants drawn uniformly,
                              # e.g. {membrane_sigma_mm: [1.3, 2.4], drape_length_mm: [0.5, 2.5]} (docs/findings/sensor_fidelity.md);
                              # also pin_jitter_mm, dot_radius_mm, blur_px, noise_std, brightness_gain/offset, image_scale,
                              # image_rotation_deg and preprocess.threshold_offset; each tap's draws are its rand_<key> columns
poses_from: null              # a touchlab dataset (collected or imported, e.g. a real one): tap i takes the pose and
                              # shear labels of its tap i instead of drawing them (a paired collection; taps ≤ its taps)
batch: null                   # null: one image at a time (today's renderer); B: B taps per call through the batched
                              # renderer (robot=sim, motion=tap, tactip_sim raster pins; no sensor-key randomisation):
                              # the same bytes for any B and any workers, within a grey level of batch=null's
workers: 1                    # processes each recording blocks of taps, written in tap order into the one dataset
