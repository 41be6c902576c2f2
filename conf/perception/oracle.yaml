# Ground-truth r, θ from the exact contour (no CNN): checks geometry, motions and policies.
_target_: touchlab.perception.oracle.OraclePerception
name: oracle
