# A 6-DoF arm in MuJoCo carrying the sensor (src/touchlab/robot/arm_model.py), driven by inverse
# kinematics (mink); its joints follow position servos with speed limits, so the sensor lags and overshoots.
# The arm is in the same MuJoCo world as the object, the pad a collision sphere on its tool: contact pushes back.
_target_: touchlab.robot.arm.ArmRobot
name: arm
frame_rate_hz: 30.0
max_depth_mm: 6.0            # refuse any pose whose pad tip is deeper than this below the object top
workspace_mm: [-200.0, 200.0, -200.0, 200.0, -20.0, 200.0]   # x_min x_max y_min y_max z_min z_max
base_mm: [-450.0, 0.0, 0.0]  # the arm's base in the work frame (the object is at the origin)
tool_length_mm: 150.0        # last wrist axis to the pad tip
dampratio: 0.6               # servo damping ratio (< 1: the joints overshoot a little)
servo_gain: 1.0              # scales every joint's servo stiffness kp (lower: the contact holds a tap further short)
physics_rate_hz: 1000.0      # servo and physics rate
ik_tolerance_mm: 0.01        # a pose the IK cannot reach this closely is refused before moving
ik_tolerance_deg: 0.01
ik_iterations: 200
singular_tolerance_deg: 3.0  # near the wrist singularity a streamed move may miss the orientation by this much about the
                             # wrist's lost axis rather than swing the wrist faster than it follows (ABB's SingArea\Wrist);
                             # a learned pose perception's tilt there is off by up to ~2°
settle_tolerance_mm: 0.01    # move_to waits until the tip is this close (and still), or still in contact
settle_timeout_s: 3.0
