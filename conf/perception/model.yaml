# A trained model's r, θ averaged over each contact's frames (an ensemble adds its members' spread).
# Which model: the job's model_path, else model_path_<motion> (model_path_tap, model_path_slide).
_target_: touchlab.perception.model.ModelPerception.from_paths
name: model
model_path: ${model_path}
motion_model_path: ${oc.select:model_path_${motion.name},null}
motion: ${motion.name}
translator_path: ${translator_path}   # the job's: a translator.pt run on the frames before the model (null: none)
threads: ${threads}           # torch threads for prediction (the job's)
device: ${device}             # where the network predicts (the job's: auto | cpu | cuda | cuda:N)
precision: ${precision}       # the job's: 32 | bf16-mixed | 16-mixed
