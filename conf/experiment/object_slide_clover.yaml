# @package _global_
# Object run (paper Fig. 11d): sliding around the clover at the default
# servo settings; the paper used cnn_b: pass model_path_slide=PATH (or model_path=PATH).
defaults:
  - override /object: clover
  - override /motion: slide
label: object_slide_clover
row:
  label: object_slide_clover
  table: objects
  mode: sliding
  experiment: "clover (Fig. 11d)"
  variation: "clover"
paper:
  cnn: "completes"
  probabilistic: "not reported"
