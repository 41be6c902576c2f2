# @package _global_
# The default training recipe: Adam with a one-cycle schedule (warm up to lr over 30 % of the steps,
# then anneal to ~0) over a short fixed budget of 6 epochs, batches of 32. In a whole reproduce it reads
# the test taps as well as the paper's recipe or better in under half its training time on 2 CPU cores
# (docs/results/training_recipe.md, docs/results/reproduce_recipes.md).
max_epochs: 6              # cnn_b meets its target at 6 (central 0.31 mm / 3.36°) and at 7 (0.31 / 3.24)
patience: 5                # early stopping on validation loss (a guard: the budget ends first)
batch_size: 32             # 128 cost 1.5x the seconds of an epoch in a whole reproduce here
lr: 1.5e-3                 # peak learning rate of the one cycle
decay: 1.0e-6              # used by lr_schedule=keras_decay only (the paper's value)
lr_schedule: onecycle
