# A curved wedge 40-90 mm from its axis over 120°, its top climbing from 15 to 35 mm as it turns (a helical
# ramp): follow its outer edge, which climbs while it turns (an open 3-D edge), 20 mm in from each end.
_target_: touchlab.object.turning_prism.TurningPrism
name: turning_prism
inner_radius_mm: 40.0
outer_radius_mm: 90.0
sweep_deg: 120.0
start_height_mm: 15.0
climb_mm: 20.0
route_margin_mm: 20.0
compliance: 0.0
