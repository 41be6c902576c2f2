# The paper's tapping CNN (Fig. 3a): conv + max-pool stages, dropout 0.25, small dense net.
# Few filters on purpose (the paper over-regularises); sized to predict in ≤ 1 ms on one CPU core.
_target_: touchlab.model.cnn.CnnA
name: cnn_a
conv_channels: [8, 16, 16, 16, 16]   # one 3×3 conv + 2×2 max-pool per entry: 128 → 4 px
dense: 32                            # hidden units of the fully connected net (int or list)
kernel_size: 3
dropout: 0.25                        # between the conv stages and the dense net
batch_norm: false
image_size: [128, 128]
