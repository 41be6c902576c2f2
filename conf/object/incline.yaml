# A 160 × 100 mm block whose flat top is 40 mm high at its centre and rises 20° along x (slope_deg: 0 is
# a level flat): the route climbs its centre line, 25 mm in from each end.
_target_: touchlab.object.incline.Incline
name: incline
length_mm: 160.0
width_mm: 100.0
height_mm: 40.0
slope_deg: 20.0
route_margin_mm: 25.0
compliance: 0.0
