# @package _global_
# Object run (paper Fig. 8d): tapping around the clover at the default
# servo settings; the paper used cnn_a: pass model_path_tap=PATH (or model_path=PATH).
defaults:
  - override /object: clover
label: object_tap_clover
row:
  label: object_tap_clover
  table: objects
  mode: tapping
  experiment: "clover (Fig. 8d)"
  variation: "clover"
paper:
  cnn: "completes"
  probabilistic: "not reported"
