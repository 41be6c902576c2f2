# @package _global_
# Table 1, sliding contact (Fig. 10d): Δ = +3 mm; every other parameter at its default (r_init 0, Δe 3 mm, r0 0, Δ 0).
# Disk, sliding; the paper used cnn_b: pass model_path_slide=PATH (or model_path=PATH).
defaults:
  - override /motion: slide
depth_offset_mm: 3.0
label: table1_slide_depth_p3
row:
  label: table1_slide_depth_p3
  table: table1
  mode: sliding
  experiment: "sliding contact (Fig. 10d)"
  variation: "Δ = +3 mm"
paper:
  cnn: "1 mm, 4°"
  probabilistic: "fail"
