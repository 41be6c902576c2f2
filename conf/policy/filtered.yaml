# Beyond Eq. 1: the servo acts on a Kalman-filtered (r, θ, curvature) and re-taps (a second contact
# after the correction, no step along the contour) where the reading is doubtful: ensemble spread,
# an improbable reading under the filter's prediction, or a sharp turn (src/touchlab/policy/filtered.py).
# Ablations: policy.filter=false (re-tap only), policy.retap=false (filter only).
_target_: touchlab.policy.filtered.FilteredServoPolicy
name: filtered
gain_r: 1.0
gain_theta: 1.0
setpoint_r_mm: 0.0
setpoint_theta_deg: 0.0
step_mm: 3.0
filter: true
retap: true
measure_r_mm: 0.5             # one contact's prediction noise (the CNN's test MAE is ~0.3 mm, 3°)
measure_theta_deg: 5.0
process_r_mm: 0.3             # per-step change the motion model misses
process_theta_deg: 2.0
process_curvature_per_m: 5.0
retap_spread_r_mm: 0.5        # re-tap when the ensemble members disagree by more than this (std)
retap_spread_theta_deg: 5.0
retap_gate: 9.21              # ... or the reading's normalised innovation exceeds this (χ², 2 dof, 99 %)
retap_turn_deg: 20.0          # ... or the correction turns the sensor by more than this
retap_step_fraction: 0.0      # the re-tap's step as a share of step_mm (0: same place along the contour)
max_retaps: 2                 # re-taps in a row before stepping on regardless
inflate: 4.0                  # widen the filter's r, θ variance by this after an improbable reading
hold_depth: false              # press the next contact towards the motion's configured depth, from the perceived
                              # depth (needs a model trained with task=edge_3d: its z target)
depth_gain: 0.5               # share of the perceived depth's error corrected at each contact
depth_step_mm: 1.0            # at most this much deeper or shallower per contact
depth_min_mm: 0.5             # the contact depth stays within [depth_min_mm, depth_max_mm] below the top
depth_max_mm: 5.5             # (the sim robot's safety limit is max_depth_mm=6)
depth_gate_r_mm: 4.0          # a contact read further off the edge than this leaves the depth as it is
