# The paper's 105 mm disk (3D-printed ABS); training data come from its 12 o'clock edge.
_target_: touchlab.object.disk.Disk
name: disk
diameter_mm: 105.0
height_mm: 10.0
