# A light CNN for real TacTip images with several targets (surface_3d): five conv stages
# (16-32-32-64-64 channels, 3×3, 2×2 max-pool, batch norm, ReLU), dense 256, dropout 0.1.
# 0.33 M parameters (cnn_deep: 1.6 M). Train it with a larger lr and a one-cycle schedule:
# `touchlab train +experiment=real_surface_3d` (conf/experiment/real_surface_3d.yaml).
_target_: touchlab.model.cnn.CnnDeep
name: cnn_real
conv_channels: [16, 32, 32, 64, 64]
dense: [256]
kernel_size: 3
dropout: 0.1
batch_norm: true
image_size: [128, 128]
