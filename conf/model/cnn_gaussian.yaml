# cnn_real with a Gaussian head: a mean and a variance per target, trained by Gaussian negative
# log-likelihood (torch.nn.GaussianNLLLoss on the normalised targets). `predict` gives the means;
# `predict_with_std` their standard deviations too, which the model and pose_model perceptions report
# as each estimate's spread. For surface_3d, edge_5d or a task with shear targets:
#   touchlab train +experiment=real_surface_3d model=cnn_gaussian path=outputs/datasets/real_surface_train.h5
# Any other CNN takes the head as a key: `model=cnn_a +model.head=gaussian`.
_target_: touchlab.model.cnn.CnnDeep
name: cnn_gaussian
conv_channels: [16, 32, 32, 64, 64]
dense: [256]
kernel_size: 3
dropout: 0.1
batch_norm: true
image_size: [128, 128]
head: gaussian                # mse (the paper's point estimate) | gaussian (mean and variance per target)
