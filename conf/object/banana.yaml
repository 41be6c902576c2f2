# YCB plastic banana: a curved outline ~190 mm long whose height varies by a few mm, weak ridges
# and an ill-defined tip.
_target_: touchlab.object.banana.Banana
name: banana
length_mm: 190.0
width_mm: 36.0
height_mm: 35.0
height_variation_mm: 4.0
