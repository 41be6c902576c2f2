# touchlab follow: a trained model (or the ground-truth oracle) servoing around a contour
# (paper §III-D, §IV-B..D). Table 1 rows and the object runs are experiments:
#   touchlab follow +experiment=table1_tap_rinit_m6 model_path_tap=.../model.pt
#   touchlab follow -m '+experiment=glob(table1_*)' model_path_tap=A.pt model_path_slide=B.pt
defaults:
  - schema_follow          # the typed keys of the job and their ranges (src/touchlab/schema.py)
  - base
  - object: disk
  - robot: sim
  - sensor: tactip_sim
  - motion: tap
  - perception: model           # model | oracle (ground-truth r, θ from the exact contour: no CNN) | a plugin's
  - policy: servo
  - override hydra/launcher: joblib
  - override hydra/sweeper: touchlab   # composes only the first job: the CLI checked them all (docs/design.md)
  - _self_
hydra:
  job:
    name: follow
tracking:
  experiment: follow
model_path: null              # perception=model: explicit model.pt or runs:/RUN_ID/model/model.pt (a list [A.pt,B.pt]: their mean); wins over the two below
model_path_tap: null          # used when motion=tap and model_path is null (the paper's cnn_a)
model_path_slide: null        # used when motion=slide and model_path is null (the paper's cnn_b)
device: auto                  # model prediction: auto (cuda if torch sees a GPU, else cpu) | cpu | cuda | cuda:N
precision: 32                 # 32 | bf16-mixed | 16-mixed (torch.autocast of the network's forward pass)
translator_path: null         # perception=model: a translator.pt from `touchlab translate`; each frame is translated (real -> sim) first
threads: null                 # torch threads for prediction (null = torch's default: all cores alone, cores/n_jobs in a joblib sweep)
r_init_mm: 0.0                # start this far off the edge at the contour's start point (+ = off the object)
depth_offset_mm: 0.0          # contacts this much deeper (+) or shallower (-) than the trained depth (paper's Δ)
max_offset_mm: 15.0           # failure: the true offset from the contour exceeds this (the edge is lost)
max_steps: null               # failure: step limit (null = 2.5 x the steps of one traversal, times the policy's
                              # most contacts per step: 1 + max_retaps for a re-tapping policy)
end_tolerance_mm: 3.0         # open contours complete within this arc length of their end
video: false                  # also write tactile.mp4 (one image per contact)
video_fps: 10.0
arrow_every: 4                # draw the sensor orientation every this many contacts
label: null                   # MLflow run name (default follow-<object>-<motion>-<perception>)
row: null                     # set by experiments: {experiment, variation} of a Table 1 row
paper: null                   # set by experiments: the paper's result for the row ({cnn, probabilistic})
start_tilt_deg: [0.0, 0.0]    # 3-D follow (a SurfaceObject, policy=pose_servo): start tilted by (roll, pitch) from the surface
max_lift_mm: 5.0              # 3-D follow: failure once the pad is this far out of contact
