# Pose-based servo for 3-D surfaces and edges (src/touchlab/policy/pose_servo.py): PI control of the perceived
# depth and tilt (and on an edge the offset across it and the yaw) towards the target pose, then step_mm
# along the surface (the route's heading) or along the perceived edge. Needs a 3-D object (object=dome, ...),
# a motion that reaches a full pose (motion=tap3d | slide3d) and a pose perception (perception=pose_oracle | a model's).
_target_: touchlab.policy.pose_servo.PoseServoPolicy
name: pose_servo
setpoint_depth_mm: 2.0     # depth of the pad tip below the surface, along its normal
setpoint_offset_mm: 0.0    # edge: offset across the edge (+ = off the object)
setpoint_yaw_deg: 0.0      # edge: the sensor's x axis from the edge normal
step_mm: 3.0               # step along the surface or edge per contact
gain_depth: 1.0            # proportional gains, share of each error corrected per contact (0, 2]
gain_tilt: 1.0
gain_offset: 1.0
gain_yaw: 1.0
integral_depth: 1.0        # integral gains [0, 1]: take out a steady error (robot=arm's contact compliance)
integral_tilt: 0.0
integral_offset: 0.0       # edge: 1.0 takes out the arm's steady push across a turning edge with the oracle (0.89 -> 0.03 mm), but
                           # adds to a learned model's offset bias (surface_following.md), so it is off by default
predict_turn: true         # carry the surface's (and edge's) turn between the last two contacts on to the next
max_turn_deg: 20.0         # ... at most this much per step
depth_min_mm: 0.5          # the commanded depth stays in [depth_min_mm, depth_max_mm]
depth_max_mm: 5.5          # (the robots refuse deeper than max_depth_mm=6)
