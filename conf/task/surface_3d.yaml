# Placeholder (the tasks helper's version replaces it): depth and tilt of a flat surface (object=flat).
name: surface_3d
targets:
  - {name: z,  column: pose_z,  unit: mm,  wrap: false}
  - {name: Rx, column: pose_Rx, unit: deg, wrap: false}
  - {name: Ry, column: pose_Ry, unit: deg, wrap: false}
central: {target: z, max_abs: 3.0}
ranges:
  pose_x: [0.0, 0.0]
  pose_y: [0.0, 0.0]
  pose_z: [0.5, 6.0]
  pose_Rx: [-25.0, 25.0]
  pose_Ry: [-25.0, 25.0]
  pose_Rz: [0.0, 0.0]
shear: null
