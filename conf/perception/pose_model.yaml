# A trained model's pose (and shear) for 3-D servoing: every target of its task (surface_3d: pose_z,
# pose_Rx, pose_Ry; edge_5d adds pose_x, pose_Rz; shear targets too) averaged over each contact's frames,
# in m and rad, with each component's σ when the model has a Gaussian head (model=cnn_gaussian) or is an
# ensemble. A PosePerception (src/touchlab/perception/base.py), for the pose servo, not the (r, θ) servo.
_target_: touchlab.perception.pose_model.ModelPosePerception.from_paths
name: pose_model
model_path: ${model_path}
motion_model_path: ${oc.select:model_path_${motion.name},null}
motion: ${motion.name}
translator_path: ${translator_path}   # the job's: a translator.pt run on the frames before the model (null: none)
threads: ${threads}           # torch threads for prediction (the job's)
device: ${device}             # where the network predicts (the job's: auto | cpu | cuda | cuda:N)
precision: ${precision}       # the job's: 32 | bf16-mixed | 16-mixed
