# The tiny preset with the training-time glass-returns redraw that runs/v8-aispo was trained with (session 10):
# half the glass objects lose their read-through returns, half the upright vessels return their rims. It cost
# real-frame accuracy (docs/data-engine.md); kept to reproduce that run and its profile:
#   python benchmarks/real_error_bands.py --synthetic data/varied2 --synthetic-frames 40 \
#       --glass-returns benchmarks/configs/tiny-glass-returns.yaml
base: tiny
train:
  glass_returns:
    drop_wrong_p: 0.5
    wrong_tolerance: 0.03
    rim_p: 0.5
    rim_height_m: [0.004, 0.015]
    rim_fraction: [0.5, 0.95]
    rim_noise: 0.004
