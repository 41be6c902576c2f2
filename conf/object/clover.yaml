# Four overlapping circular lobes: reflex corners where the lobes meet.
_target_: touchlab.object.clover.Clover
name: clover
lobe_radius_mm: 30.0
lobe_offset_mm: 30.0   # lobe centres from the object centre
height_mm: 10.0
