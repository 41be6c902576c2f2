# @package _global_
# 3-D edge following (issue 25), sliding along the turning prism's outer edge (climbing while it turns): the pose servo holds the
# set-point depth normal to the top, centred on the edge and facing its normal.
# Oracle perception by default (the ground-truth pose); a pose model: perception=<its option>.
defaults:
  - override /object: turning_prism
  - override /policy: pose_servo
  - override /motion: slide3d
  - override /perception: pose_oracle
label: edge3d_turning_prism_slide
row:
  label: edge3d_turning_prism_slide
  table: edge3d
  mode: sliding
  experiment: "turning prism (edge)"
  variation: "turning_prism"
