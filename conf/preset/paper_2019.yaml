# The paper exactly: its counts (§III-C, §IV: 2000 training taps (1600/400), 2000 test taps) and its
# training recipe (conf/recipe/paper_2019.yaml: Adam lr 1e-4 with Keras decay, batch 32, at most 30
# epochs, patience 5), about four times the training time of preset=paper.
name: paper_2019
train_taps: 2000
test_taps: 2000
models: [cnn_a, cnn_b, pin_bayes]
train:                      # settings for every `touchlab train` step
  recipe: paper_2019
tap_model: cnn_a                  # follows by tapping use this model (the paper's Fig. 3a)
slide_model: cnn_b                # follows by sliding use this one (Fig. 3b)
follow: ["table1_*", "object_*"]  # experiments (conf/experiment globs): all Table 1 rows and object runs
