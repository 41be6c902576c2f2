# Provided by the touchlab-example plugin package.
_target_: touchlab_example.rounded_square.RoundedSquare
name: rounded_square
side_mm: 80.0
corner_radius_mm: 10.0
height_mm: 10.0
