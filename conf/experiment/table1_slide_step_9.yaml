# @package _global_
# Table 1, sliding contact (Fig. 10b): Δe = 9 mm; every other parameter at its default (r_init 0, Δe 3 mm, r0 0, Δ 0).
# Disk, sliding; the paper used cnn_b: pass model_path_slide=PATH (or model_path=PATH).
defaults:
  - override /motion: slide
policy:
  step_mm: 9.0
label: table1_slide_step_9
row:
  label: table1_slide_step_9
  table: table1
  mode: sliding
  experiment: "sliding contact (Fig. 10b)"
  variation: "Δe = 9 mm"
paper:
  cnn: "3 mm, 34°"
  probabilistic: "fail"
