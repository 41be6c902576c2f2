# Reference TacTip (docs/design.md): the skin as a MuJoCo flex shell (127 pin vertices inside a pinned
# ring) over a gel of vertex springs, pressed onto the object's collision geometry. Slow (about a
# second per tap); `touchlab calibrate` fits tactip_sim to it. Same image type and camera keys.
_target_: touchlab.sensor.tactip_flex.TactipFlex
name: tactip_flex
pad_radius_mm: 20.0
pin_rings: 6                  # 127 pins, the same lattice as tactip_sim
max_polar_deg: 65.0
pin_length_mm: 3.0
skin_radius_mm: 0.4           # collision half-thickness of the skin (its vertices sit this far inside the pad)
skin_young_pa: 2.0e5          # stretch elasticity of the skin (its tension)
skin_poisson: 0.4
skin_thickness_mm: 1.0
skin_mass_g: 100.0                # skin and the gel moving with it; heavy vertices keep the penetration under 0.1 mm
gel_stiffness_n_per_m: 5.0    # spring from each pin vertex to its rest place, per axis (the gel)
gel_damping_ns_per_m: 0.15    # damper beside it (about 1.4x critical: the skin settles within a frame or two)
friction: 1.0
timestep_s: 0.001             # discrete integrator; 33 substeps per 30 fps frame
contact_timeconst_s: 0.002    # stiffened contact, 2 x timestep (MuJoCo's default 0.02 s lets the skin sink millimetres)
contact_impedance: 0.99        # solimp d0 (MuJoCo default 0.9): with the time constant, keeps penetration under 0.1 mm
frame_rate_hz: 30.0           # the robot's frame rate: each read simulates one frame interval
image_size: [128, 128]
camera_height_mm: 30.0
dot_radius_mm: 0.6
blur_px: 0.8
noise_std: 3.0
seed: 0
