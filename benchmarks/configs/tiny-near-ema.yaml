# The bundled model's pipeline (tiny-near-fill.yaml: the near-side hole fill) with a moving average of the weights
# (session 34, `train.ema_decay`): the run validates and exports the average over about the last 500 steps.
# Why: the bundled v25 is the element-wise mean of two fine-tunes from one basin (v22 and v24), and that mean was
# better on the real frames and the synthetic test split than either; an average kept during one run is the same
# idea without a second run.
base: tiny
model:
  input:
    fill: inpaint_near
train:
  ema_decay: 0.998
