# The tiny preset correcting the tighter near-side inpainting (session 30): each object of the mask inpainted
# only from the measured pixels at most 4 % (tiny-near-fill.yaml: 8 %) behind the 30th percentile of the ring
# around it. On the val split of data/varied2 the 8 % fill still leaves the tops of tall objects far (their top
# third 68 mm farther than their bottom third, relative to the truth); at 4 % 53 mm, and the fill alone scores
# 45.0 mm on the object pixels against 45.9 (tall objects 67.7 against 76.4; plates 45 against 33)
# (benchmarks/results/session30/fill_objects_varied2_val.json). On the real D435 frames' 7 objects 35.8 mm against
# 44.4 (benchmarks/results/session30/objects_real_d435.json). Chosen from 10 tolerance/percentile pairs tried on
# the val split and those two frames (scratch); the others were worse on one or the other.
base: tiny
model:
  input:
    fill: inpaint_near_tight
