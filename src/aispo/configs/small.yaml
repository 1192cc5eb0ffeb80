# The tiny preset made ~5x wider where the network thinks (RGB encoder, raw-depth encoder, fusion, decoder),
# for the issue's 15-40 M "small" row. The shape encoder keeps tiny's widths, so a tiny stage-1 run
# (`--prior`) serves it.
name: small
base: tiny
model:
  rgb_encoder:
    embed_dim: 256
    depth: 8
    num_heads: 4
    patch_size: 14
    out_indices: [1, 3, 5, 7]
  depth_encoder:
    embed_dim: 64
    depths: [2, 2, 4, 2]
    num_heads: [2, 4, 8, 16]
    window_size: 8
    patch_size: 4
    drop_path_rate: 0.0
  fusion:
    dim: 256
    num_heads: 8
    mlp_ratio: 2.0
    stride: 16
  decoder:
    branch_channels: [64, 128, 256, 256]
    features: 64
    output: fill_residual
    confidence: true
    confidence_resolution: half
train:
  lr: 5.0e-4
