# Paper Table "ablation", row "w.o. Shape Prior Encoder", on the tiny preset's widths.
name: ablation-no-shape-prior
base: tiny
model:
  use_shape_prior: false
