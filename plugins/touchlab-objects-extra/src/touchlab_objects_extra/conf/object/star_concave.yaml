# Provided by the touchlab-objects-extra plugin package: a 5-point star with concave corners.
_target_: touchlab_objects_extra.outlines.ConcaveStar
name: star_concave
points: 5
outer_radius_mm: 45.0
inner_radius_mm: 25.0
tip_radius_mm: 4.0
height_mm: 10.0
