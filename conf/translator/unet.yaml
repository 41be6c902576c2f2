# A small U-Net mapping a real tactile image to the simulated one at the same pose (touchlab translate).
# The default trains on 200 pairs of 128x128 images x 30 epochs on two CPU cores in minutes.
_target_: touchlab.translation.unet.UNet
name: unet
base_channels: 8      # channels at full image size, doubled at every halving
depth: 3              # halvings (image sides must be multiples of 2**depth)
batch_norm: true      # after every convolution (false: sometimes collapses to a dark image on sparse pins)
