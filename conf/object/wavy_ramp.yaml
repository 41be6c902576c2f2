# A 180 × 80 mm ramp, 35 mm high at its centre, climbing 8° along x with a 3 mm, 50 mm-long sine wave on
# top (tilts from about −13° to +28° along the route).
_target_: touchlab.object.wavy_ramp.WavyRamp
name: wavy_ramp
length_mm: 180.0
width_mm: 80.0
height_mm: 35.0
slope_deg: 8.0
amplitude_mm: 3.0
wavelength_mm: 50.0
route_margin_mm: 25.0
compliance: 0.0
