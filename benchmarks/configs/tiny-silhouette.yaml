# The tiny preset with the stage-2 silhouette term (session 24): L1 on a band of 2 pixels either side of the
# object mask's outline, weight 1.0 next to the paper's 1.0 (all pixels) and 0.8 (object pixels). On the grasp
# frames the bundled v16 fails transparent targets by "too wide" in 20 % of trials (the U-Net 9 %): its depth
# runs from the glass to the table across the outline instead of stepping, and the planner reads the ramp as
# a wider object.
base: tiny
train:
  beta_silhouette: 1.0
  silhouette_radius: 2
