# A cylinder 40 mm in radius and 150 mm long lying along x: the route goes round its side across the top,
# between where it tilts 50° each way.
_target_: touchlab.object.cylinder.Cylinder
name: cylinder
radius_mm: 40.0
length_mm: 150.0
route_tilt_deg: 50.0
compliance: 0.0
