# The paper's structure at small widths, trainable on a 2-core CPU. No pretrained DINOv2 can be fetched on
# such a machine, so the RGB encoder trains here (freeze_rgb: false); the shape encoder stays frozen.
name: tiny
model:
  input:
    size: [240, 320]        # 4:3 at RealSense's 320x240 scale; 16:9 frames run at 240x432 (padded), never squeezed
    fit: aspect
    multiple: 16
    fill: inpaint           # the base the decoder corrects: OpenCV inpainting of the holes and the mask
  max_depth: 3.0
  use_rgb: true
  use_shape_prior: true
  freeze_rgb: false
  pretrained: false
  rgb_weights: null
  depth_weights: null
  rgb_encoder:
    embed_dim: 96
    depth: 4
    num_heads: 3
    patch_size: 14
    out_indices: [0, 1, 2, 3]
  shape_encoder:
    embed_dim: 96
    depth: 4
    num_heads: 3
    patch_size: 16
    out_indices: [0, 1, 2, 3]
  shape_decoder_depth: 2
  depth_encoder:
    embed_dim: 32
    depths: [1, 1, 2, 1]
    num_heads: [1, 2, 4, 8]
    window_size: 8
    patch_size: 4
    drop_path_rate: 0.0
  fusion:
    dim: 128
    num_heads: 4
    mlp_ratio: 2.0
    stride: 16
  decoder:
    branch_channels: [32, 64, 128, 128]
    features: 48
    output: fill_residual   # a correction of the raw depth's hole fill: starts at inpainting, not at a constant
    confidence: true        # and a per-pixel P(depth within 5 %) head on detached features
    confidence_resolution: half  # at half resolution, its logits upsampled
train:
  lr: 1.0e-3
  weight_decay: 0.01
  batch_size: 8
  epochs: 20
  prior_batch_size: 16
  prior_epochs: 10
  warmup_steps: 50
  grad_clip: 1.0
  alpha_full: 1.0
  alpha_masked: 0.8
  alpha_sobel: 0.5
  beta_full: 1.0
  beta_masked: 0.8
  num_workers: 2
  seed: 0
