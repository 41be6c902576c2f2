# A flat slab much larger than the pad (40 mm): the surface_3d task taps its centre (object.tap_inset).
_target_: touchlab.object.flat.Flat
name: flat
size_mm: 120.0
height_mm: 10.0
