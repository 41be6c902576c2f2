# A user's own mesh file (STL, OBJ, PLY): object=mesh object.path=FILE. The top is ray-cast into a
# height field every resolution_mm; route_mm: [[x, y], ...] (mm, footprint centred on the origin) gives the
# route over the top, or null for a line along x across it, route_margin_mm in from its ends.
_target_: touchlab.object.mesh.MeshObject
name: mesh
path: null
unit_mm: 1.0
resolution_mm: 0.5
route_mm: null
route_margin_mm: 20.0
compliance: 0.0
