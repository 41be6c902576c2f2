# A 2-D edge read with the tap's depth: radial offset r, depth z, angle θ.
name: edge_3d
targets:
  - {name: r,     column: pose_x,  unit: mm,  wrap: false}
  - {name: z,     column: pose_z,  unit: mm,  wrap: false}
  - {name: theta, column: pose_Rz, unit: deg, wrap: false}
central: {target: r, max_abs: 3.0}
ranges:
  pose_x: [-6.0, 9.0]
  pose_y: [0.0, 0.0]
  pose_z: [1.5, 5.0]     # depth of the tap below the object's top surface (+ = pressed in), mm
  pose_Rx: [-1.0, 1.0]
  pose_Ry: [-1.0, 1.0]
  pose_Rz: [-45.0, 45.0]
shear: null
