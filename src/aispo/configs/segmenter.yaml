# The mask predictor for completion without a user mask (src/aispo/segmenter.py): transparent and specular
# pixels from RGB and raw depth, trained on the data engine's instance materials, at the tiny model's input.
name: segmenter
base: tiny
model:
  arch: segmenter
  input:
    size: [240, 320]
    fit: aspect
    multiple: 16            # the U-Net's four stride-2 stages
    fill: push_pull         # it takes no hole fill (push_pull: nothing computed outside the network)
  channels: [24, 48, 96, 192]
train:
  lr: 2.0e-3
  batch_size: 16
  epochs: 10
  colour_jitter:            # the engine's distractors and tinted glass come in every colour, real objects too:
    saturation: 0.5         # a hue turned all the way round leaves the segmenter no colour to call glass
    hue: 0.5
