# @package _global_
# Object run (paper Fig. 11f): sliding around the banana at the default
# servo settings; the paper used cnn_b: pass model_path_slide=PATH (or model_path=PATH).
defaults:
  - override /object: banana
  - override /motion: slide
label: object_slide_banana
row:
  label: object_slide_banana
  table: objects
  mode: sliding
  experiment: "banana (Fig. 11f)"
  variation: "banana"
paper:
  cnn: "fails at the tip (no well-defined edge)"
  probabilistic: "not reported"
