# The Gymnasium environment touchlab/EdgeFollow-v0 (src/touchlab/envs): an agent corrects each
# contact's radial offset and angle while the sensor steps along an object's edge. The same groups
# as `touchlab follow`, so every object/sensor/robot/motion plugin works here:
#   import gymnasium, touchlab.envs
#   env = gymnasium.make("touchlab/EdgeFollow-v0", overrides=["object=brick", "motion=slide"])
defaults:
  - schema_env            # the typed keys of the environment and their ranges (src/touchlab/schema.py)
  - base
  - object: disk
  - robot: sim
  - sensor: tactip_sim
  - motion: tap
  - _self_
hydra:
  job:
    name: env
tracking:
  experiment: rl               # where examples/train_sb3_edge_follow.py logs its runs
step_mm: 3.0                   # tangential step of every action (the paper's Δe along the sensor's new tangent)
max_dr_mm: 5.0                 # action[0] = ±1: move ±this along the sensor's axis (+ = off the object, as r)
max_dtheta_deg: 30.0           # action[1] = ±1: turn the sensor ±this (counter-clockwise +) before the move
r_init_mm: 0.0                 # each episode starts this far off the edge (+ = off the object), facing the normal
r_init_jitter_mm: 0.0          # ... plus U(-this, +this), drawn from the episode's seed
random_start: false            # closed contours: start at a uniformly random point of the outline (else index 0)
depth_offset_mm: 0.0           # contacts this much deeper (+) or shallower (-) than the motion's (the paper's Δ)
max_offset_mm: 15.0            # terminated: the true offset from the contour exceeds this (the edge is lost)
max_steps: null                # truncated after this many actions (null = 2.5 x the steps of one traversal)
end_tolerance_mm: 3.0          # open contours complete within this arc length of their end
reward:
  progress: 1.0                # x (arc length the followed contour point advanced) / step_mm
  offset: 1.0                  # minus this x |r| / max_offset_mm at the new contact
  lost: 10.0                   # losing the edge (or a move the robot refuses) gives -this as the whole reward
  completed: 10.0              # bonus on the step that completes the contour
