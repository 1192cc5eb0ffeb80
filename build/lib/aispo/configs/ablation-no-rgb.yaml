# Paper Table "ablation", row "w.o. RGB encoder", on the tiny preset's widths.
name: ablation-no-rgb
base: tiny
model:
  use_rgb: false
