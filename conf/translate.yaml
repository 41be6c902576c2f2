# touchlab translate: learn to map REAL tactile images to the SIMULATED images at the same labelled poses
# (real-to-sim translation), from paired datasets: tap i of `sim` was rendered at the labelled pose of tap i
# of `real`. Writes translator.pt, which `touchlab evaluate translator_path=...` and follow's model
# perception (`translator_path=...`) run in front of a sim-trained pose model.
defaults:
  - schema_translate       # the typed keys of the job and their ranges (src/touchlab/schema.py)
  - base
  - translator: unet       # the image-to-image network (conf/translator)
  - override hydra/launcher: joblib
  - override hydra/sweeper: touchlab   # composes only the first job: the CLI checked them all (docs/design.md)
  - _self_
hydra:
  job:
    name: translate
tracking:
  experiment: translate
real: ???                  # the real dataset (.h5, e.g. from `touchlab import`)
sim: ???                   # the paired sim dataset (.h5): as many taps as real, tap i at real tap i's pose
frame: 0                   # the frame of each tap that is paired
max_taps: 200              # the first this many taps are used (at most the datasets' taps)
val_fraction: 0.1          # held-out pairs: validation L1 and the before/after image distances
epochs: 30
batch_size: 16
lr: 1.0e-3                 # Adam
gradient_weight: 0.0       # > 0 adds L1 between the images' spatial gradients (sharper pin edges)
shift_augmentation: 0.03   # both images of a pair shifted by the same random integer, up to this fraction of the size
accelerator: auto          # CPU here, GPU when present
threads: null              # torch intra-op threads (null = all cores)
examples: 6                # held-out pairs drawn in translation_examples.png
