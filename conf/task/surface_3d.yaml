# A flat surface: depth of the tap z and the sensor's tilt (roll Rx, pitch Ry) against it.
name: surface_3d
targets:
  - {name: z,  column: pose_z,  unit: mm,  wrap: false}
  - {name: Rx, column: pose_Rx, unit: deg, wrap: false}
  - {name: Ry, column: pose_Ry, unit: deg, wrap: false}
central: {target: z, max_abs: 3.0}     # the band evaluate calls "central": |true z| <= 3 mm
ranges:
  pose_x: [0.0, 0.0]
  pose_y: [0.0, 0.0]
  pose_z: [0.5, 6.0]     # depth of the tap (indentation), mm
  pose_Rx: [-25.0, 25.0]
  pose_Ry: [-25.0, 25.0]
  pose_Rz: [0.0, 0.0]
shear: null              # or {shear_x: [-5, 5], shear_y: [-5, 5], shear_Rz: [-5, 5]}: perturbation during the tap
