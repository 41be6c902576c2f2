# @package _global_
# 3-D edge following (issue 25), tapping along the turning prism's outer edge (climbing while it turns): the pose servo holds the
# set-point depth normal to the top, centred on the edge and facing its normal.
# Oracle perception by default (the ground-truth pose); a pose model: perception=<its option>.
defaults:
  - override /object: turning_prism
  - override /policy: pose_servo
  - override /motion: tap3d
  - override /perception: pose_oracle
label: edge3d_turning_prism
row:
  label: edge3d_turning_prism
  table: edge3d
  mode: tapping
  experiment: "turning prism (edge)"
  variation: "turning_prism"
