# The paper's protocol: a 2-D edge, its radial offset r and angle θ (the default task).
name: edge_2d
targets:                 # what a model predicts, in this order
  - {name: r,     column: pose_x,  unit: mm,  wrap: false}
  - {name: theta, column: pose_Rz, unit: deg, wrap: false}
central: {target: r, max_abs: 3.0}     # evaluate's central band: |true r| <= 3 mm (the paper's)
ranges:                  # collection range of every pose component [low, high], mm / deg
  pose_x: [-6.0, 9.0]    # r, + = off the object
  pose_y: [0.0, 0.0]
  pose_z: [3.5, 3.5]     # the tip's depth below the top at the tap's bottom: motion=tap starts 1.5 mm above and travels 5 mm
  pose_Rx: [-1.0, 1.0]   # tilt jitter
  pose_Ry: [-1.0, 1.0]
  pose_Rz: [-45.0, 45.0] # θ
shear: null              # or {shear_x: [-5, 5], shear_y: [-5, 5], shear_Rz: [-5, 5]}: perturbation during the tap
