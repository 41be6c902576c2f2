# The paper's "foil": a circle with a pointed tip where two tangent lines meet at a sharp corner.
_target_: touchlab.object.teardrop.Teardrop
name: teardrop
radius_mm: 40.0
tip_distance_mm: 90.0   # from the circle centre to the tip
height_mm: 10.0
