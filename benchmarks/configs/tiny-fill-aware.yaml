# The tiny preset whose raw-depth encoder also reads the hole fill its decoder corrects and the object mask
# (session 19). The bundled v16 adds a correction to the inpainting fill without seeing that fill: on real frame
# 080 it puts the shoulders of two PET bottles 16 cm too near, and shifting the fill by 10 cm shifts its output
# by 10 cm everywhere. Fine-tuned from a raw-only model with `--init`, the added input channels start at zero.
base: tiny
model:
  depth_encoder:
    inputs: [raw, fill, mask]
