# The tiny preset at 48 x 64 px: seconds per run, for tests of the training loop.
name: micro
base: tiny
model:
  input:
    size: [48, 64]
  fusion:
    stride: 16
train:
  batch_size: 4
  prior_batch_size: 4
  warmup_steps: 2
  num_workers: 0
