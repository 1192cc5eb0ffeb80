# Paper Table "ablation", row "w. only Raw Depth Encoder", on the tiny preset's widths.
name: ablation-depth-only
base: tiny
model:
  use_rgb: false
  use_shape_prior: false
