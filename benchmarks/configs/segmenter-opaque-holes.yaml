# The segmenter with holes punched into opaque objects' raw depth while it trains (`aispo.data.opaque_holes`).
# On the two masked real D435 frames its false positives are opaque plastics with raw depth missing on 29-38 %
# of their pixels, more than the engine's sensor drops on most of its opaque objects (session 24): holes without
# refraction or highlights should not read as glass. Half of the opaque objects of a frame lose 20-60 % of their
# measured pixels, in patches about 12 pixels across at the frame's resolution.
base: segmenter
train:
  opaque_holes:
    p: 0.5
    fraction: [0.2, 0.6]
    blob_px: 12.0
