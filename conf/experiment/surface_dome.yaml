# @package _global_
# 3-D surface following (issue 25), tapping over the dome (apex crossed along x, the top tilting 35° each way): the pose servo holds the
# set-point depth normal to the surface, stepping along the object's route.
# Oracle perception by default (the ground-truth pose); a pose model: perception=<its option>.
defaults:
  - override /object: dome
  - override /policy: pose_servo
  - override /motion: tap3d
  - override /perception: pose_oracle
label: surface_dome
row:
  label: surface_dome
  table: surface3d
  mode: tapping
  experiment: "dome (surface)"
  variation: "dome"
