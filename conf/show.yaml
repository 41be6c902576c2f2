# touchlab show object=NAME: the outline with its normals beside a MuJoCo render.
defaults:
  - schema_show          # the typed keys of the job and their ranges (src/touchlab/schema.py)
  - base
  - object: disk
  - robot: sim
  - sensor: tactip_sim
  - override hydra/launcher: joblib
  - override hydra/sweeper: touchlab   # composes only the first job: the CLI checked them all (docs/design.md)
  - _self_
hydra:
  job:
    name: show
tracking:
  enabled: false
what: object        # object: outline + render; tap: a strip of the frames of one tap
normals_every_mm: 6.0
render_size_px: 480
tap:
  r_mm: 0.0
  theta_deg: 0.0
  contour_angle_deg: 90.0   # the contour point whose outward normal points this way (90 = 12 o'clock)
