# A second fine-tuning round of the bundled segmenter (seg35) with the moving average, on a new frame order
# (seed 1): the control that session 35's depth-cue runs are paired with (the same start, steps, lr and order).
base: segmenter
train:
  ema_decay: 0.998
  seed: 1
