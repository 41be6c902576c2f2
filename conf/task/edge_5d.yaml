# A 2-D edge read with depth and the sensor's tilt: r, z, roll Rx, pitch Ry, angle θ.
name: edge_5d
targets:
  - {name: r,     column: pose_x,  unit: mm,  wrap: false}
  - {name: z,     column: pose_z,  unit: mm,  wrap: false}
  - {name: Rx,    column: pose_Rx, unit: deg, wrap: false}
  - {name: Ry,    column: pose_Ry, unit: deg, wrap: false}
  - {name: theta, column: pose_Rz, unit: deg, wrap: false}
central: {target: r, max_abs: 3.0}
ranges:
  pose_x: [-6.0, 9.0]
  pose_y: [0.0, 0.0]
  pose_z: [1.5, 5.0]
  pose_Rx: [-15.0, 15.0]
  pose_Ry: [-15.0, 15.0]
  pose_Rz: [-45.0, 45.0]
shear: null
