# @package _global_
# Table 1, sliding contact (Fig. 10c): r0 = +2 mm; every other parameter at its default (r_init 0, Δe 3 mm, r0 0, Δ 0).
# Disk, sliding; the paper used cnn_b: pass model_path_slide=PATH (or model_path=PATH).
defaults:
  - override /motion: slide
policy:
  setpoint_r_mm: 2.0
label: table1_slide_r0_p2
row:
  label: table1_slide_r0_p2
  table: table1
  mode: sliding
  experiment: "sliding contact (Fig. 10c)"
  variation: "r0 = +2 mm"
paper:
  cnn: "2 mm, 9°"
  probabilistic: "fail"
