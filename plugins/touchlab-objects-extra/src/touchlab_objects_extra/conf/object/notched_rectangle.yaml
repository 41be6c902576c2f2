# Provided by the touchlab-objects-extra plugin package: a rounded rectangle with a notch in its right side.
_target_: touchlab_objects_extra.outlines.NotchedRectangle
name: notched_rectangle
width_mm: 90.0
length_mm: 60.0
corner_radius_mm: 8.0
notch_width_mm: 16.0
notch_depth_mm: 10.0
height_mm: 10.0
