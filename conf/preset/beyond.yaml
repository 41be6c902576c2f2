# Beyond the paper (docs/results/beyond_paper.md): the paper's protocol, and beside it the filtered,
# re-tapping policy on models trained on collections that span the depths and the compliance the
# Table 1 rows and objects produce. Rows of `servo` (the paper's training) and `filtered` (the
# ranges' training) side by side in the report's table1_policies.md.
name: beyond
train_taps: 2000
test_taps: 2000
models: [cnn_a, cnn_b]
train:
  recipe: paper_2019              # the training docs/results/beyond_paper.md was measured with
tap_model: cnn_a
slide_model: cnn_b
follow: ["table1_*", "object_*"]
policies: [servo, filtered]       # servo: the paper's models; every other policy: the ranges' models
ensemble: 2                       # models per kind trained on the ranges (different seeds): their spread drives re-taps
range_taps: 1000                  # taps per extra collection
range_collections:                # each: overrides of one extra `touchlab collect`; trained on with train.h5
  - "motion.depth_mm=2.0 tilt_jitter_deg=3"     # 0.5 mm indentation: sliding at Δ = -1 mm
  - "motion.depth_mm=3.5 tilt_jitter_deg=3"     # tapping at Δ = -1.5 mm
  - "motion.depth_mm=7.5 tilt_jitter_deg=3"     # tapping at Δ = +2.5 mm, sliding at Δ = +3 mm
  - "object=brick motion.depth_mm=5.0 tilt_jitter_deg=3"   # the compliant brick halves the indentation
  - "object=brick motion.depth_mm=7.0 tilt_jitter_deg=3"
