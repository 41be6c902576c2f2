# Paper Eq. 1: unit gains, set-point (0 mm, 0 deg), 3 mm steps along the predicted tangent.
_target_: touchlab.policy.servo.ServoPolicy
name: servo
gain_r: 1.0
gain_theta: 1.0
setpoint_r_mm: 0.0
setpoint_theta_deg: 0.0
step_mm: 3.0
