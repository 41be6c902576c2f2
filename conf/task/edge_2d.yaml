# Placeholder (the tasks helper's version replaces it): the paper's 2-D edge, (r, θ) of a disk's edge.
name: edge_2d
targets:
  - {name: r,     column: pose_x,  unit: mm,  wrap: false}
  - {name: theta, column: pose_Rz, unit: deg, wrap: false}
central: {target: r, max_abs: 3.0}
ranges:
  pose_x: [-6.0, 9.0]
  pose_y: [0.0, 0.0]
  pose_z: [3.5, 3.5]      # the tap's tip depth below the top: start_above_mm 1.5 - depth_mm 5.0 of motion=tap
  pose_Rx: [-1.0, 1.0]    # the paper's tilt jitter
  pose_Ry: [-1.0, 1.0]
  pose_Rz: [-45.0, 45.0]
shear: null
