# touchlab calibrate-real: fit tactip_sim's constants to labelled real TacTip images (docs/design.md).
# Each of the first `taps` taps of reference_path (at most 200) is made by the sim at its labelled pose and
# shear (as `touchlab collect poses_from=` makes it) and passed through `preprocess`; the pin fields and the
# blurred images of sim and real are compared and the keys in `fit` searched (bounded Powell) to match them.
#   touchlab calibrate-real reference_path=outputs/datasets/real_surface_train.h5
#       # fits, logs to MLflow, writes the option tactip_sim_rings331_real into ./touchlab_conf/sensor/ (or
#       # $TOUCHLAB_CONF/sensor/) and the run dir, and prints the collect command that uses it
defaults:
  - schema_calibrate-real     # the typed keys of the job and their ranges (src/touchlab/schema.py)
  - base
  - object: flat
  - robot: sim
  - sensor: tactip_sim_rings331    # the fast sensor whose constants are fitted (the real skin's 331 pins on rings)
  - motion: tap
  - task: surface_3d               # which labels a tap's pose and shear come from (collect's poses_from)
  - override hydra/launcher: joblib
  - override hydra/sweeper: touchlab   # composes only the first job: the CLI checked them all (docs/design.md)
  - _self_
hydra:
  job:
    name: calibrate-real
tracking:
  experiment: calibrate-real
robot:
  frame_rate_hz: 10.0              # the fit's taps: 12 frames a tap instead of 30 (the labelled frame is about
                                   # the same: docs/design.md); every trial renders every tap
sensor:                            # rendered at the real camera's crop size, then brought to the real look by preprocess
  image_size: [420, 420]
task:
  ranges:
    pose_z: [1.0, 5.0]
  shear: {shear_x: [-5, 5], shear_y: [-5, 5], shear_Rz: [-5, 5]}
preprocess: {crop: null, threshold: [61, 5], circle_mask_radius: 196, size: [128, 128]}   # conf/sensor/tactip_sim_rings331.yaml's
reference_path: ???                # the labelled taps (a touchlab dataset: `touchlab import` makes one of real data)
taps: 200                          # its first taps compared (at most 200); with several frames a tap, its middle one
contour_angle_deg: 90.0            # as collect's
fit: [dot_radius_mm, camera_height_mm, membrane_sigma_mm, pin_length_mm, normal_push, shear_max_mm,
      shear_length_mm, press_shear_mm, threshold_offset]   # sensor keys; threshold_offset: preprocess.threshold's
bounds:
  dot_radius_mm: [0.15, 0.8]
  camera_height_mm: [21.0, 60.0]
  membrane_sigma_mm: [0.5, 8.0]
  drape_length_mm: [0.0, 6.0]
  pin_length_mm: [0.5, 8.0]
  normal_push: [0.0, 1.0]
  shear_max_mm: [0.0, 5.0]
  shear_length_mm: [0.05, 30.0]
  press_shear_mm: [0.0, 2.0]
  press_shear_length_mm: [0.05, 10.0]
  threshold_offset: [-5.0, 20.0]
  image_rotation_deg: [-45.0, 45.0]
  skin_give: [0.0, 0.6]
  gel_flow: [0.0, 6.0]
  shear_spread_mm: [0.0, 15.0]
weights:                           # each distance divided by its value before the fit, then weighted
  pin_field: 1.0                   # Σ‖sim field − real field‖² / Σ‖real field‖² on the common grid
  image: 1.0                       # mean |blurred sim − blurred real| / 255 inside the disc
compare:
  radius_px: 56.0                  # pins and pixels within this radius of the image centre (inside both pads)
  grid_step_px: 8.0                # the common grid the pin fields are smoothed onto
  blur_px: 3.0                     # σ of the image blur (about half the pin spacing at 128×128)
  rest_taps: 20                    # each set's rest pins: their mean places over its shallowest taps
max_evaluations: 200
install: true                      # also write the option <sensor>_real into the user's config folder
install_dir: null                  # that folder (null: $TOUCHLAB_CONF, else ./touchlab_conf); never the packaged configs
shown_taps: 6                      # taps drawn real | sim before | sim after
