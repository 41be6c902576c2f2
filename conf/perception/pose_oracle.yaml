# Ground-truth pose relative to a 3-D surface or edge (depth, tilt; on an edge also offset and yaw) from
# the object's exact geometry (no model): checks the pose servo, the 3-D motions and the 3-D metrics.
_target_: touchlab.perception.pose_oracle.PoseOraclePerception
name: pose_oracle
