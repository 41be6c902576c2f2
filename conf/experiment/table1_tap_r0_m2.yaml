# @package _global_
# Table 1, tapping contact (Fig. 7c): r0 = -2 mm; every other parameter at its default (r_init 0, Δe 3 mm, r0 0, Δ 0).
# Disk, tapping; the paper used cnn_a: pass model_path_tap=PATH (or model_path=PATH).
policy:
  setpoint_r_mm: -2.0
label: table1_tap_r0_m2
row:
  label: table1_tap_r0_m2
  table: table1
  mode: tapping
  experiment: "tapping contact (Fig. 7c)"
  variation: "r0 = -2 mm"
paper:
  cnn: "1 mm, 6°"
  probabilistic: "fail"
