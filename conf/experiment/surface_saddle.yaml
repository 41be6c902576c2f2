# @package _global_
# 3-D surface following (issue 25), tapping over the saddle (across the centre 30° off x: climbing and rolling): the pose servo holds the
# set-point depth normal to the surface, stepping along the object's route.
# Oracle perception by default (the ground-truth pose); a pose model: perception=<its option>.
defaults:
  - override /object: saddle
  - override /policy: pose_servo
  - override /motion: tap3d
  - override /perception: pose_oracle
label: surface_saddle
row:
  label: surface_saddle
  table: surface3d
  mode: tapping
  experiment: "saddle (surface)"
  variation: "saddle"
