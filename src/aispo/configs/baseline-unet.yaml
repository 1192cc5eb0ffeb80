# The learned baseline of the comparison tables: a DFNet-style RGB-D U-Net (src/aispo/baselines/unet.py),
# trained by the same loop, loss, data and budget as the tiny AISPO.
name: baseline-unet
base: tiny
model:
  arch: unet
  unet_channels: [24, 48, 96, 192, 256]
