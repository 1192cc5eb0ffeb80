# The learned baseline of the comparison tables: a DFNet-style RGB-D U-Net (src/aispo/baselines/unet.py),
# trained by the same loop, loss, data and budget as the tiny AISPO.
name: baseline-unet
base: tiny
model:
  arch: unet
  channels: [24, 48, 96, 192, 256]
  output: fill_residual   # as the tiny AISPO: both learned rows start from the same hole fill
