# @package _global_
# Table 1, sliding contact (Fig. 10b): Δe = 6 mm; every other parameter at its default (r_init 0, Δe 3 mm, r0 0, Δ 0).
# Disk, sliding; the paper used cnn_b: pass model_path_slide=PATH (or model_path=PATH).
defaults:
  - override /motion: slide
policy:
  step_mm: 6.0
label: table1_slide_step_6
row:
  label: table1_slide_step_6
  table: table1
  mode: sliding
  experiment: "sliding contact (Fig. 10b)"
  variation: "Δe = 6 mm"
paper:
  cnn: "1 mm, 15°"
  probabilistic: "fail"
