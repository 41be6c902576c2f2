# @package _global_
# Object run (paper Fig. 8c): tapping around the teardrop at the default
# servo settings; the paper used cnn_a: pass model_path_tap=PATH (or model_path=PATH).
defaults:
  - override /object: teardrop
label: object_tap_teardrop
row:
  label: object_tap_teardrop
  table: objects
  mode: tapping
  experiment: "teardrop (Fig. 8c)"
  variation: "teardrop"
paper:
  cnn: "completes (overshoot at the tip)"
  probabilistic: "not reported"
