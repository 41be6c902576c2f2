# The paper's counts (§III-C, §IV): 2000 training taps (1600/400), 2000 test taps.
name: paper
train_taps: 2000
test_taps: 2000
models: [cnn_a, cnn_b, pin_bayes]
train:                      # settings for every `touchlab train` step
  max_epochs: 60
