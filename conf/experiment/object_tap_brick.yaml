# @package _global_
# Object run (paper Fig. 8e): tapping around the brick at the default
# servo settings; the paper used cnn_a: pass model_path_tap=PATH (or model_path=PATH).
defaults:
  - override /object: brick
label: object_tap_brick
row:
  label: object_tap_brick
  table: objects
  mode: tapping
  experiment: "brick (Fig. 8e)"
  variation: "brick"
paper:
  cnn: "completes (compliant; less overshoot at corners)"
  probabilistic: "not reported"
