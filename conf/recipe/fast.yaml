# @package _global_
# The default training recipe: Adam with a one-cycle schedule (warm up to lr over 30 % of the steps,
# then anneal to ~0) over a short fixed budget, batches of 128. Reaches the paper recipe's accuracy
# in under a third of its training time on 2 CPU cores (docs/results/training_recipe.md).
max_epochs: 14             # cnn_b met its target at 14 epochs, not at 12
patience: 5                # early stopping on validation loss
batch_size: 128
lr: 3.0e-3                 # peak learning rate of the one cycle
decay: 1.0e-6              # used by lr_schedule=keras_decay only (the paper's value)
lr_schedule: onecycle
