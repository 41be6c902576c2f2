# Laser-cut lamina: radii 30, 40, 50, 60 mm in 90 degree segments, closed by a step (sharp corner).
_target_: touchlab.object.volute.Volute
name: volute
radii_mm: [30.0, 40.0, 50.0, 60.0]
segment_deg: 90.0
height_mm: 6.0
