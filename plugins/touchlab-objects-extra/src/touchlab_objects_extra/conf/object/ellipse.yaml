# Provided by the touchlab-objects-extra plugin package: an ellipse, semi-axes 60 x 35 mm.
_target_: touchlab_objects_extra.outlines.Ellipse
name: ellipse
semi_x_mm: 60.0
semi_y_mm: 35.0
height_mm: 10.0
