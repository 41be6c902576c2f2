# @package _global_
# Table 1, sliding contact (Fig. 10a): r_init = 0 mm; every other parameter at its default (r_init 0, Δe 3 mm, r0 0, Δ 0).
# Disk, sliding; the paper used cnn_b: pass model_path_slide=PATH (or model_path=PATH).
defaults:
  - override /motion: slide
r_init_mm: 0.0
label: table1_slide_rinit_0
row:
  label: table1_slide_rinit_0
  table: table1
  mode: sliding
  experiment: "sliding contact (Fig. 10a)"
  variation: "r_init = 0 mm"
paper:
  cnn: "1 mm, 12°"
  probabilistic: "fail"
