# @package _global_
# 3-D surface following (issue 25), sliding over the dome (apex crossed along x, the top tilting 35° each way): the pose servo holds the
# set-point depth normal to the surface, stepping along the object's route.
# Oracle perception by default (the ground-truth pose); a pose model: perception=<its option>.
defaults:
  - override /object: dome
  - override /policy: pose_servo
  - override /motion: slide3d
  - override /perception: pose_oracle
label: surface_dome_slide
row:
  label: surface_dome_slide
  table: surface3d
  mode: sliding
  experiment: "dome (surface)"
  variation: "dome"
