# A 5 mm wide ridge along a volute spiral, radii 20..60 mm in 180 degree segments (open contour).
_target_: touchlab.object.spiral.Spiral
name: spiral
radii_mm: [20.0, 30.0, 40.0, 50.0, 60.0]
segment_deg: 180.0
ridge_width_mm: 5.0
height_mm: 6.0
