# The sensor as a MuJoCo mocap body, moved in the work frame.
_target_: touchlab.robot.sim.SimRobot
name: sim
frame_rate_hz: 30.0
max_depth_mm: 6.0          # refuse any pose whose pad tip is deeper than this below the object top
workspace_mm: [-300.0, 300.0, -300.0, 300.0, -20.0, 300.0]   # x_min x_max y_min y_max z_min z_max
