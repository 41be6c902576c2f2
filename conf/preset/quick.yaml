# A first try in a few minutes: fewer taps and epochs (numbers are not the paper's).
name: quick
train_taps: 300
test_taps: 200
models: [cnn_a, pin_bayes]
train:                            # the paper's schedule, shortened (as measured on 2026-12-13)
  recipe: paper_2019
  max_epochs: 8
  lr: 1.0e-3
tap_model: cnn_a
slide_model: cnn_a                # quick: no cnn_b, slides use cnn_a too
follow: ["table1_tap_rinit_0", "table1_slide_rinit_0", "object_tap_clover"]
