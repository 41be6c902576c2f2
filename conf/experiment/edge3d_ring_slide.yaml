# @package _global_
# 3-D edge following (issue 25), sliding along the ring's rim (a closed 3-D edge): the pose servo holds the
# set-point depth normal to the top, centred on the edge and facing its normal.
# Oracle perception by default (the ground-truth pose); a pose model: perception=<its option>.
defaults:
  - override /object: ring
  - override /policy: pose_servo
  - override /motion: slide3d
  - override /perception: pose_oracle
label: edge3d_ring_slide
row:
  label: edge3d_ring_slide
  table: edge3d
  mode: sliding
  experiment: "ring (edge)"
  variation: "ring"
