# The tiny preset correcting the near-side inpainting (session 29): each object of the mask is inpainted only
# from the measured pixels on the near side of what surrounds it (`aispo.baselines.inpaint_near_side`).
# Plain inpainting carries the wall beyond a bottle's neck into the bottle (2.6 m at the neck of a bottle 0.63 m
# away, synthetic test frame 00018/0003), and the network never sees its base (the fill is not one of the depth
# encoder's inputs), so it has to guess how far off that base is; v16 kept 2.6 m there. As a method of its own
# the near-side fill scores 42 mm against 52 mm on the val split's object pixels, 47 against 56 on the test
# split (benchmarks/results/session29/fill_*.json).
base: tiny
model:
  input:
    fill: inpaint_near
