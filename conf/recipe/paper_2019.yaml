# @package _global_
# The paper's training recipe (§III-B): Adam, lr 1e-4 with Keras-style decay 1e-6 stepped every batch
# (lr / (1 + decay · iterations)), batches of 32, early stopping on validation loss with patience 5,
# at most 30 epochs (what `touchlab reproduce preset=paper_2019` trains with).
max_epochs: 30
patience: 5
batch_size: 32
lr: 1.0e-4
decay: 1.0e-6
lr_schedule: keras_decay
