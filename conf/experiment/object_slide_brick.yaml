# @package _global_
# Object run (paper Fig. 11e): sliding around the brick at the default
# servo settings; the paper used cnn_b: pass model_path_slide=PATH (or model_path=PATH).
defaults:
  - override /object: brick
  - override /motion: slide
label: object_slide_brick
row:
  label: object_slide_brick
  table: objects
  mode: sliding
  experiment: "brick (Fig. 11e)"
  variation: "brick"
paper:
  cnn: "completes (larger overshoot at corners)"
  probabilistic: "not reported"
