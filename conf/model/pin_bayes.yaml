# Baseline: pin displacements (OpenCV blob detection, nearest-neighbour matching to reference
# pins) classified by naive Bayes over an (r, θ) grid with smoothed histogram likelihoods.
_target_: touchlab.model.pin_bayes.PinBayes
name: pin_bayes
r_classes: 15          # grid over the training r range
theta_classes: 18      # grid over the training θ range
bins: 10               # histogram bins per displacement component
smoothing: 1.0         # Laplace pseudo-count per bin
estimate: map          # map (class centre) | mean (posterior mean)
match_radius_px: 6.0   # a pin farther than this from its reference is treated as missing
min_area_px: 4.0
max_area_px: 200.0
min_threshold: 40
threshold_step: 20
