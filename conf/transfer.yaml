# touchlab transfer: the sim-to-real benchmark (docs/results/sim_to_real.md). Models trained on simulated
# taps are scored on a real dataset, per target, against a model trained on the real taps; the transfer
# gap is (sim-trained MAE on the real test taps) / (real-trained MAE). Each lever (a sim sensor that looks
# like the real one, calibration against real images, randomisation, real-to-sim translation, the real
# images' batch statistics, a correction of the readings, fine-tuning)
# is one row on and off; every step is a child MLflow run of one parent.
#   touchlab transfer                                  # the public cr_tactip surface_3d data, imported first:
#   touchlab import task=surface_3d folder=<tactile_data_shear>/data/cr_tactip/surface_3d/train_data dataset=real_surface_train
#   touchlab import task=surface_3d folder=<tactile_data_shear>/data/cr_tactip/surface_3d/val_data dataset=real_surface_val
# A re-run with the same workdir reuses every dataset and model whose request is unchanged.
defaults:
  - schema_transfer          # the typed keys of the job and their ranges (src/touchlab/schema.py)
  - base
  - task: surface_3d
  - override hydra/launcher: joblib
  - override hydra/sweeper: touchlab   # composes only the first job: the CLI checked them all (docs/design.md)
  - _self_
hydra:
  job:
    name: transfer
tracking:
  experiment: transfer
name: surface_3d                 # the benchmark's name: its workdir and MLflow run name
workdir: ${paths.outputs}/transfer/${name}
real_train: ${paths.outputs}/datasets/real_surface_train.h5   # real labelled taps: the reference trains on all
real_test: ${paths.outputs}/datasets/real_surface_val.h5      # real taps every model is scored on
labelled_taps: 200               # the first N real_train taps the levers may use (calibration, translation, fine-tuning)
sim_taps: 1200                   # taps of each simulated training set
seed: 0                          # every step's seed is derived from it
sim:                             # collect overrides of every simulated collection (the real data's task and look)
  - object=flat
  - task.ranges.pose_z=[1.0,5.0]
  - "task.shear={shear_x:[-5,5],shear_y:[-5,5],shear_Rz:[-5,5]}"
  - sensor.image_size=[420,420]
sensors:                         # the simulated sensors compared, each {name, overrides: collect overrides}; the last is the levers' base
  # the 469-pin hexagonal lattice matched to the real images by eye (docs/results/sim_pretraining.md)
  - {name: hex, overrides: [sensor.pin_rings=12, sensor.dot_radius_mm=0.33,
                            "preprocess={crop:[50,50,320,320],threshold:[61,5],circle_mask_radius:158,size:[128,128]}"]}
  # the real skin's 331 pins on 10 concentric rings, camera fitted to the real images (conf/sensor/tactip_sim_rings331.yaml)
  - {name: rings331, overrides: [sensor=tactip_sim_rings331,
                                 "preprocess={threshold:[61,5],circle_mask_radius:196,size:[128,128]}"]}
levers: [calibration, randomisation, translation, reading, adapt, correction, finetune]   # rows on top of the base sensor: calibration | randomisation | translation | reading | adapt | correction | finetune
randomisation:                   # collect's sensor_randomization for the randomisation lever ({key: [low, high]}, each tap its own)
  dot_radius_mm: [0.38, 0.52]
  image_scale: [0.95, 1.0]
  image_rotation_deg: [-3.0, 3.0]
  pin_jitter_mm: [0.0, 0.1]
  blur_px: [0.4, 1.4]
  noise_std: [0.0, 6.0]
  brightness_gain: [0.8, 1.2]
  preprocess.threshold_offset: [3.0, 7.0]
  membrane_sigma_mm: [1.4, 2.6]
  pin_length_mm: [3.0, 5.0]
  normal_push: [0.4, 0.9]
  shear_max_mm: [0.05, 1.0]
  press_shear_mm: [0.1, 0.4]
train:                           # train overrides of every model (the real-data recipe)
  - +experiment=real_surface_3d
  - threads=1
sim_train: [max_epochs=12, patience=12]     # added for the models trained on simulated taps
finetune_train: [max_epochs=12, patience=12, lr=5.0e-4]   # added when fine-tuning on the labelled taps
translate: [epochs=30, threads=1]   # overrides of the translation lever's `touchlab translate`
adapt: [threads=1]               # overrides of the adapt lever's `touchlab adapt` (batch statistics of real_train's images, no labels)
correct: [threads=1]             # overrides of the correction lever's `touchlab correct` (fitted on the labelled taps)
calibrate: [max_evaluations=40, "fit=[membrane_sigma_mm,pin_length_mm,shear_max_mm,dot_radius_mm]"]   # overrides of the calibration lever's `touchlab calibrate-real`
reading_rounds: 2                # the reading lever: rounds of reading the labelled taps with the latest sim model and
                                 # collecting and training again with the camera turn and depth zero that undo its error; the best round is kept
reference_model: null            # a model.pt trained on real_train; null: train it here with `train`
overrides: []                    # extra overrides given to every step
device: auto                     # evaluate predicts on: auto | cpu | cuda | cuda:N
precision: 32                    # 32 | bf16-mixed | 16-mixed
deterministic: true              # every training deterministic (one intra-op thread): the same seed, the same table
retrain: false                   # true: train every model again, even one whose request is unchanged
