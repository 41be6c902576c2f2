# The paper's counts (§III-C, §IV): 2000 training taps (1600/400), 2000 test taps, trained with the
# fast recipe (conf/recipe/fast.yaml); preset=paper_2019 trains with the paper's own recipe instead.
name: paper
train_taps: 2000
test_taps: 2000
models: [cnn_a, cnn_b, pin_bayes]
train:                      # settings for every `touchlab train` step
  recipe: fast
tap_model: cnn_a                  # follows by tapping use this model (the paper's Fig. 3a)
slide_model: cnn_b                # follows by sliding use this one (Fig. 3b)
follow: ["table1_*", "object_*"]  # experiments (conf/experiment globs): all Table 1 rows and object runs
