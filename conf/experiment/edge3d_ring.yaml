# @package _global_
# 3-D edge following (issue 25), tapping along the ring's rim (a closed 3-D edge): the pose servo holds the
# set-point depth normal to the top, centred on the edge and facing its normal.
# Oracle perception by default (the ground-truth pose); a pose model: perception=<its option>.
defaults:
  - override /object: ring
  - override /policy: pose_servo
  - override /motion: tap3d
  - override /perception: pose_oracle
label: edge3d_ring
row:
  label: edge3d_ring
  table: edge3d
  mode: tapping
  experiment: "ring (edge)"
  variation: "ring"
