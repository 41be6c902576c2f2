# @package _global_
# 3-D surface following (issue 25), sliding over the lying cylinder's side (round it across the top): the pose servo holds the
# set-point depth normal to the surface, stepping along the object's route.
# Oracle perception by default (the ground-truth pose); a pose model: perception=<its option>.
defaults:
  - override /object: cylinder
  - override /policy: pose_servo
  - override /motion: slide3d
  - override /perception: pose_oracle
object:
  route_tilt_deg: 35.0   # the route to where the side tilts 35° (tactip_sim represents tilts up to 40°)
label: surface_cylinder_slide
row:
  label: surface_cylinder_slide
  table: surface3d
  mode: sliding
  experiment: "cylinder (surface)"
  variation: "cylinder"
