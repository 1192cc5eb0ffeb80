# The tiny preset correcting the near-side inpainting (session 29): each object of the mask is inpainted only
# from the measured pixels on the near side of what surrounds it (`aispo.baselines.inpaint_near_side`).
# Plain inpainting carries the wall beyond a bottle's neck into the bottle, and the network never sees its
# base (the fill is not one of the depth encoder's inputs), so it has to guess how far off that base is: on
# the synthetic test split v16's tall glass (bottles, wine glasses) kept a median object MAE of 64 mm against
# 37 mm over all objects. As a base, the near-side fill is 37 mm against 44 mm on 80 val frames.
base: tiny
model:
  input:
    fill: inpaint_near
