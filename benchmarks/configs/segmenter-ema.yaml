# The segmenter with a moving average of its weights (session 34, `train.ema_decay`): the run validates and exports
# the average over about the last 500 steps. Neighbouring fine-tunes of the bundled segmenter move the real-frame
# IoU by about 0.03 either way (sessions 28-33); an average over the end of one run should sit in the middle of
# what its last steps visit rather than at one of them.
base: segmenter
train:
  ema_decay: 0.998
