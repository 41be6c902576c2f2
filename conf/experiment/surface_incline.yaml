# @package _global_
# 3-D surface following (issue 25), tapping over the inclined flat (20°, up its centre line): the pose servo holds the
# set-point depth normal to the surface, stepping along the object's route.
# Oracle perception by default (the ground-truth pose); a pose model: perception=<its option>.
defaults:
  - override /object: incline
  - override /policy: pose_servo
  - override /motion: tap3d
  - override /perception: pose_oracle
label: surface_incline
row:
  label: surface_incline
  table: surface3d
  mode: tapping
  experiment: "incline (surface)"
  variation: "incline"
