# segmenter-round2 with true returns on glass and metal (`train.true_returns`, session 35): half of the
# transparent and specular objects of each training frame get their true depth on 30-100 % of their pixels, in
# patches, so that a measured depth does not read as "opaque" and the colour image has to carry the decision.
base: segmenter
train:
  ema_decay: 0.998
  seed: 1
  true_returns:
    p: 0.5
    fraction: [0.3, 1.0]
    blob_px: 12.0
    noise: 0.005
