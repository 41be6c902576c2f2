# @package _global_
# Object run (paper Fig. 11a): sliding around the volute at the default
# servo settings; the paper used cnn_b: pass model_path_slide=PATH (or model_path=PATH).
defaults:
  - override /object: volute
  - override /motion: slide
label: object_slide_volute
row:
  label: object_slide_volute
  table: objects
  mode: sliding
  experiment: "volute (Fig. 11a)"
  variation: "volute"
paper:
  cnn: "fails at the sharp corner"
  probabilistic: "not reported"
