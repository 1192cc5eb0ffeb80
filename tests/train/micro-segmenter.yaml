# The segmenter preset at 48 x 64 px: seconds per run, for tests of the training loop.
name: micro-segmenter
base: segmenter
model:
  input:
    size: [48, 64]
  channels: [8, 16, 32, 64]
train:
  batch_size: 4
  warmup_steps: 2
  num_workers: 0
