# @package _global_
# Object run (paper Fig. 8f): tapping around the banana at the default
# servo settings; the paper used cnn_a: pass model_path_tap=PATH (or model_path=PATH).
defaults:
  - override /object: banana
label: object_tap_banana
row:
  label: object_tap_banana
  table: objects
  mode: tapping
  experiment: "banana (Fig. 8f)"
  variation: "banana"
paper:
  cnn: "fails at the tip (no well-defined edge)"
  probabilistic: "not reported"
