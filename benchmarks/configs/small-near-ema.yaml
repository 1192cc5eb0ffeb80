# The small preset (23.5 M parameters) on the bundled tiny model's pipeline: the near-side hole fill and a moving
# average of the weights (tiny-near-ema.yaml). Its shape encoder has tiny's widths, so the bundled model's frozen
# encoder serves as the stage-1 prior (`--prior src/aispo/checkpoints/aispo-tiny-synth`).
# Why: session 40 found the tiny network fitting its own training frames no better than unseen ones.
base: small
model:
  input:
    fill: inpaint_near
train:
  ema_decay: 0.998
