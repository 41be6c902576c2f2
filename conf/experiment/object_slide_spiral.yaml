# @package _global_
# Object run (paper Fig. 11b): sliding around the spiral at the default
# servo settings; the paper used cnn_b: pass model_path_slide=PATH (or model_path=PATH).
defaults:
  - override /object: spiral
  - override /motion: slide
label: object_slide_spiral
row:
  label: object_slide_spiral
  table: objects
  mode: sliding
  experiment: "spiral (Fig. 11b)"
  variation: "spiral"
paper:
  cnn: "completes"
  probabilistic: "not reported"
