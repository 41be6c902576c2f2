# @package _global_
# Object run (paper Fig. 8b): tapping around the spiral at the default
# servo settings; the paper used cnn_a: pass model_path_tap=PATH (or model_path=PATH).
defaults:
  - override /object: spiral
label: object_tap_spiral
row:
  label: object_tap_spiral
  table: objects
  mode: tapping
  experiment: "spiral (Fig. 8b)"
  variation: "spiral"
paper:
  cnn: "completes"
  probabilistic: "not reported"
