# segmenter-round2 with modality dropout: a training frame's raw depth is dropped whole with chance 0.3, so that
# the segmenter learns the colour image's evidence of glass beside the raw depth's holes (session 40).
base: segmenter
train:
  ema_decay: 0.998
  seed: 1
  depth_dropout: 0.3
