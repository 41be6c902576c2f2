# @package _global_
# Object run (paper Fig. 11c): sliding around the teardrop at the default
# servo settings; the paper used cnn_b: pass model_path_slide=PATH (or model_path=PATH).
defaults:
  - override /object: teardrop
  - override /motion: slide
label: object_slide_teardrop
row:
  label: object_slide_teardrop
  table: objects
  mode: sliding
  experiment: "teardrop (Fig. 11c)"
  variation: "teardrop"
paper:
  cnn: "fails at the sharp corner"
  probabilistic: "not reported"
