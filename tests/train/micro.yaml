# The tiny preset at 64 px: seconds per run, for tests of the training loop.
name: micro
base: tiny
model:
  resolution: 64
  fusion:
    grid: 4
train:
  batch_size: 4
  prior_batch_size: 4
  warmup_steps: 2
  num_workers: 0
