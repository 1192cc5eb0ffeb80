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
  colour_jitter:            # the depth presets' small hue shift: the three-box frames' RGB is noise, and a full
    hue: 0.02               # hue turn of it kept the 30-step loop below the test's IoU bar (0.26-0.33, not 0.5)
