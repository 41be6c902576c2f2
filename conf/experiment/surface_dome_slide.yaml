# @package _global_
# 3-D surface following (issue 25): sliding over the dome along its route with the pose servo
# (2 mm depth, normal to the surface). Oracle perception by default; a pose model: perception=<its option>.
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
