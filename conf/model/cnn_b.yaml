# The paper's sliding CNN (Fig. 3b): unpooled conv stages in front of cnn_a; the trainer applies
# 0–2 % random shifts by default (CnnB.default_shift_fraction).
_target_: touchlab.model.cnn.CnnB
name: cnn_b
pre_channels: [8]                    # 3×3 conv stages at full resolution, no pooling
conv_channels: [8, 16, 16, 16, 16]
dense: 32
kernel_size: 3
dropout: 0.25
batch_norm: false
image_size: [128, 128]
