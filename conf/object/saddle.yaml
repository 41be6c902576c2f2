# A 140 mm square saddle, z = 40 mm + (x² − y²) / (2 · 120 mm): the route crosses the centre 30° off x,
# where the top both climbs and rolls.
_target_: touchlab.object.saddle.Saddle
name: saddle
size_mm: 140.0
height_mm: 40.0
curvature_radius_mm: 120.0
route_angle_deg: 30.0
route_margin_mm: 25.0
compliance: 0.0
