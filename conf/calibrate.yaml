# touchlab calibrate: fit tactip_sim's constants to the soft-pad reference tactip_flex (docs/design.md).
# The same presses, slides and whole taps on the disk edge go through both sensors; their
# pin-displacement fields are compared and the constants in `fit` searched (bounded Powell) to match them.
#   touchlab calibrate                      # fits, logs to MLflow, writes the option tactip_sim_calibrated into
#                                           # ./touchlab_conf/sensor/ (or $TOUCHLAB_CONF/sensor/) and the run dir
#   touchlab collect sensor=tactip_sim_calibrated   # then uses it (from the same folder, or with --config-dir DIR)
#   touchlab calibrate install=false        # only writes <run dir>/tactip_sim_calibrated.yaml
defaults:
  - schema_calibrate          # the typed keys of the job and their ranges (src/touchlab/schema.py)
  - base
  - object: disk
  - robot: sim
  - sensor: tactip_sim             # the fast sensor whose constants are fitted
  - sensor@reference: tactip_flex  # the reference it is fitted to
  - motion: tap                    # the tap of tap_frames (the one datasets are collected with)
  - override hydra/launcher: joblib
  - override hydra/sweeper: touchlab   # composes only the first job: the CLI checked them all (docs/design.md)
  - _self_
hydra:
  job:
    name: calibrate
tracking:
  experiment: calibrate
contour_angle_deg: 90.0            # the disk's 12 o'clock edge, where the training taps are
hold_frames: 2                     # frames held at the bottom before a press is read (0: read as a tap passes, still moving)
taps:                              # presses: every combination
  r_mm: [-6.0, -3.0, 0.0, 3.0, 6.0, 9.0]   # the training range
  theta_deg: [-30.0, 0.0, 30.0]
  depth_mm: [1.5, 3.5]             # tip depth below the surface at the bottom of the press (a tap reaches 3.5)
  lift_mm: []                      # also read each press after rising this far (short of its depth): a tap's way up
slides:                            # a press then a slide, one per direction of the sensor frame
  directions_deg: [0.0, 90.0, 180.0, 270.0]
  r_mm: 0.0
  depth_mm: 1.5                    # the paper's sliding depth
  distance_mm: 6.0
  frames: 10
tap_frames:                        # whole taps of `motion`: each frame a dataset keeps is a contact (the way down and up)
  r_mm: [-4.5, -3.0, -1.5, 0.0, 1.5, 3.0, 4.5]
  theta_deg: [0.0, 30.0]
  frames_kept: 7                   # as collect's frames_kept
  hysteresis: false                # also compare each tap's way up − way down at the same depth (frames_kept // 2 contacts per tap)
fit: [membrane_sigma_mm, drape_length_mm, pin_length_mm, normal_push, shear_max_mm, shear_length_mm,
      press_shear_mm, press_shear_length_mm]   # the last two: the skin's hysteresis (a tap's way down vs up)
weights:                           # how much each contact of a kind counts in the fit (0: reported, not fitted)
  tap: 0.0                         # presses: reported, not fitted (a tap never holds still; its frames are `frame`)
  lift: 1.0
  slide: 1.0
  frame: 1.0                       # kept frames of tap_frames
  hysteresis: 1.0                  # their way-up − way-down differences (with tap_frames.hysteresis)
bounds:
  membrane_sigma_mm: [0.5, 8.0]
  drape_length_mm: [0.0, 6.0]
  pin_length_mm: [0.5, 8.0]
  normal_push: [0.0, 1.0]
  shear_max_mm: [0.0, 5.0]
  shear_length_mm: [0.05, 30.0]
  press_shear_mm: [0.0, 2.0]
  press_shear_length_mm: [0.05, 10.0]
  edge_shear_mm: [0.0, 2.0]
  edge_shear_length_mm: [0.05, 10.0]
  release_length_mm: [0.0, 5.0]
max_evaluations: 500
match_dot_size: false              # also set dot_radius_mm so the pins' dots at rest are as large as the reference's (images, not pin fields)
install: true                      # also write the option <sensor>_calibrated into the user's config folder
install_dir: null                  # that folder (null: $TOUCHLAB_CONF, else ./touchlab_conf); never the packaged configs
quiver_contacts: 8                 # contacts drawn in the quiver plot
