# A deeper, wider CNN for real TacTip images and tasks with several targets (surface_3d, edge_5d):
# five conv stages with batch norm and 2×2 max-pool, dropout, a two-layer dense net.
# The paper's cnn_a (8-16 channels, 32 dense units) is sized for two targets on simulated images.
# 1.6 M parameters; a training step on a batch of 32 128×128 images takes about 5× cnn_a's on a CPU.
# Cheaper: model.conv_channels=[16,32,64,128,256] (about 0.6× the time).
_target_: touchlab.model.cnn.CnnDeep
name: cnn_deep
conv_channels: [32, 64, 128, 128, 256]   # one 3×3 conv + 2×2 max-pool + batch norm + ReLU per entry: 128 → 4 px
dense: [256, 64]                         # two hidden dense layers
kernel_size: 3
dropout: 0.25                            # between the conv stages and the dense net
batch_norm: true
image_size: [128, 128]
