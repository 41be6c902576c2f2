# @package _global_
# 3-D surface following (issue 25), sliding over the wavy ramp (8° climb with a 3 mm sine wave, −13° to +28°): the pose servo holds the
# set-point depth normal to the surface, stepping along the object's route.
# Oracle perception by default (the ground-truth pose); a pose model: perception=<its option>.
defaults:
  - override /object: wavy_ramp
  - override /policy: pose_servo
  - override /motion: slide3d
  - override /perception: pose_oracle
label: surface_wavy_ramp_slide
row:
  label: surface_wavy_ramp_slide
  table: surface3d
  mode: sliding
  experiment: "wavy ramp (surface)"
  variation: "wavy_ramp"
