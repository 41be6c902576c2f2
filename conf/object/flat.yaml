# A round flat slab much larger than the pad (40 mm): the surface_3d task taps its centre (object.tap_inset),
# where no edge is within 55 mm.
_target_: touchlab.object.flat.Flat
name: flat
diameter_mm: 150.0
height_mm: 10.0
