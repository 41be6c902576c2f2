# YCB foam brick: a compliant rectangle with rounded corners.
_target_: touchlab.object.brick.Brick
name: brick
width_mm: 50.0
length_mm: 75.0
corner_radius_mm: 3.0
height_mm: 50.0
compliance: 0.5     # 0 rigid .. 1 very soft: the share of indentation the object absorbs
