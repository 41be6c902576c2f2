# @package _global_
# Object run (paper Fig. 8a): tapping around the volute at the default
# servo settings; the paper used cnn_a: pass model_path_tap=PATH (or model_path=PATH).
defaults:
  - override /object: volute
label: object_tap_volute
row:
  label: object_tap_volute
  table: objects
  mode: tapping
  experiment: "volute (Fig. 8a)"
  variation: "volute"
paper:
  cnn: "completes (overshoot at the step corner)"
  probabilistic: "not reported"
