# Every number from the paper (AISPO, RA-L 2026, Sec. "Experiment Setup").
name: paper
model:
  input:
    size: [256, 256]        # "trained and evaluated at a resolution of 256x256"
    fit: aspect             # not in the paper: frames keep their aspect (short side 256, padded to 16)
    multiple: 16
  max_depth: 3.0            # not in the paper: the metric head's range, sigmoid * max_depth
  use_rgb: true
  use_shape_prior: true
  freeze_rgb: true          # "we freeze the parameters of the RGB encoder"
  pretrained: false         # true: timm fetches DINOv2-B (lvd142m) and Swin-B weights from the hub
  rgb_weights: null         # or a local .safetensors file in timm's layout
  depth_weights: null
  rgb_encoder:              # DINOv2-base, intermediate blocks 2/5/8/11
    embed_dim: 768
    depth: 12
    num_heads: 12
    patch_size: 14
    out_indices: [2, 5, 8, 11]
  shape_encoder:            # epsilon: 8 ViT blocks, patch 16, 8 heads, width 768
    embed_dim: 768
    depth: 8
    num_heads: 8
    patch_size: 16
    out_indices: [1, 3, 5, 7]
  shape_decoder_depth: 8    # D: 8 ViT blocks
  depth_encoder:            # psi: Swin, patch 4, 1 channel, width 128, (2, 2, 18, 2), (4, 8, 16, 32), window 16
    embed_dim: 128
    depths: [2, 2, 18, 2]
    num_heads: [4, 8, 16, 32]
    window_size: 16
    patch_size: 4
    drop_path_rate: 0.1
  fusion:                   # Gamma: 4 cross-attention blocks, width 1024, 8 heads
    dim: 1024
    num_heads: 8
    mlp_ratio: 4.0
    stride: 16              # one token per 16 px: the shape-prior grid
  decoder:                  # DPT: "input channel of 192", branches 256/512/1024/1024
    branch_channels: [256, 512, 1024, 1024]
    features: 192
    output: metric          # sigmoid * max_depth
train:
  lr: 8.0e-5                # AdamW, both stages
  weight_decay: 0.05
  batch_size: 64            # stage 2
  epochs: 300
  prior_batch_size: 128     # stage 1
  prior_epochs: 300
  warmup_steps: 500
  grad_clip: 1.0
  alpha_full: 1.0
  alpha_masked: 0.8
  alpha_sobel: 0.5
  beta_full: 1.0
  beta_masked: 0.8
  num_workers: 8
  seed: 0
