# @package _global_
# Table 1, tapping contact (Fig. 7a): r_init = 0 mm; every other parameter at its default (r_init 0, Δe 3 mm, r0 0, Δ 0).
# Disk, tapping; the paper used cnn_a: pass model_path_tap=PATH (or model_path=PATH).
r_init_mm: 0.0
label: table1_tap_rinit_0
row:
  label: table1_tap_rinit_0
  table: table1
  mode: tapping
  experiment: "tapping contact (Fig. 7a)"
  variation: "r_init = 0 mm"
paper:
  cnn: "1 mm, 6°"
  probabilistic: "2 mm, 25°"
