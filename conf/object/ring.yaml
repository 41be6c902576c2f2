# A mug-like ring, 90 mm across with an 8 mm wall, 60 mm tall: follow the outer edge of its rim all round
# (a closed 3-D edge, counter-clockwise from 12 o'clock).
_target_: touchlab.object.ring.Ring
name: ring
outer_diameter_mm: 90.0
wall_mm: 8.0
height_mm: 60.0
compliance: 0.0
