# @package _global_
# Table 1, tapping contact (Fig. 7d): Δ = -1.5 mm; every other parameter at its default (r_init 0, Δe 3 mm, r0 0, Δ 0).
# Disk, tapping; the paper used cnn_a: pass model_path_tap=PATH (or model_path=PATH).
depth_offset_mm: -1.5
label: table1_tap_depth_m1p5
row:
  label: table1_tap_depth_m1p5
  table: table1
  mode: tapping
  experiment: "tapping contact (Fig. 7d)"
  variation: "Δ = -1.5 mm"
paper:
  cnn: "0 mm, 8°"
  probabilistic: "fail"
