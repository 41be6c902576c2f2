# @package _global_
# Table 1, tapping contact (Fig. 7b): Δe = 9 mm; every other parameter at its default (r_init 0, Δe 3 mm, r0 0, Δ 0).
# Disk, tapping; the paper used cnn_a: pass model_path_tap=PATH (or model_path=PATH).
policy:
  step_mm: 9.0
label: table1_tap_step_9
row:
  label: table1_tap_step_9
  table: table1
  mode: tapping
  experiment: "tapping contact (Fig. 7b)"
  variation: "Δe = 9 mm"
paper:
  cnn: "1 mm, 17°"
  probabilistic: "fail"
