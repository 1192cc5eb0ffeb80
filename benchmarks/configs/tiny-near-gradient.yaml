# The tiny preset on the near-side fill (tiny-near-fill.yaml, session 29) with the stage-2 shape term
# (session 30): the L1 of the gradient of the error over the object pixels at four scales
# (`aispo.losses.error_gradient_l1`), weight 1.0 beside the paper's 1.0 (all pixels) and 0.8 (object pixels).
# The bundled v22 tilts objects: on real frame 080 the tops of the standing bottles come out several cm
# nearer than the truth while the L1 is fair on average. On 30 val frames of data/varied2 with v22 the term is
# 0.013 against 0.032 for the object L1 (scratch measurement), so at 1.0 it is about a third of the loss.
# Not trained yet: on the val split v22 tilts tall objects the other way (top third ~32 mm too far against the
# bottom third, scratch), so matching the synthetic shapes could push the real tops nearer still.
base: tiny
model:
  input:
    fill: inpaint_near
train:
  beta_gradient: 1.0
