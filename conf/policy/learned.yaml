# A trained network on the perceived (r, θ) (src/touchlab/policy/learned.py), from `touchlab train-policy`:
#   touchlab follow policy=learned policy.model_path=outputs/runs/train-policy/<time>/policy.pt perception=oracle
_target_: touchlab.policy.learned.LearnedPolicy
name: learned
model_path: null             # the policy.pt `touchlab train-policy` wrote, or runs:/RUN_ID/policy.pt
setpoint_r_mm: 0.0           # hold this radial offset (+ = off the object): the network sees r - setpoint_r_mm
step_mm: 3.0                 # tangential step of every contact (the paper's Δe)
