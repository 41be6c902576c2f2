# The 331-pin skin of tactip_sim_rings331 set up as the Bristol cr_tactip rig of the public surface_3d data
# (tactile_data_shear, cr_tactip/surface_3d), from its first 200 labelled train_data taps only
# (docs/results/sim_to_real.md, "Reading the real rig"): the camera turned -19.5° against the sim's (what the
# reading lever of `touchlab transfer` reads from a sim-trained model's errors on those taps), and the skin's
# give, the rig's depth zero and the sliding shear chosen among variants by the MAE their sim-trained models
# make on those taps. Collect it as tactip_sim_rings331 (420×420 through the real preprocessing):
#   touchlab collect sensor=tactip_sim_rings331_cr sensor.image_size=[420,420] task=surface_3d object=flat \
#     'preprocess={threshold:[61,5],circle_mask_radius:196,size:[128,128]}'
_target_: touchlab.sensor.tactip_sim.TactipSim
name: tactip_sim_rings331_cr
pad_radius_mm: 20.0
pin_rings: 10                # rings around the centre pin: 1 + 3·n·(n+1) pins in either layout (6 → 127, 10 → 331)
pin_layout: rings            # hex: hexagonal grid | rings: concentric circles, as the real TacTip skins (tactip_sim_rings127/331)
ring_pins: null              # pin_layout rings: pins on each ring, one count per ring (null: 6·k on ring k)
pin_jitter_mm: 0.0           # std of a random offset of each pin's rest place along the pad, drawn from seed (0: none)
max_polar_deg: 65.0          # polar angle of the outermost ring on the hemisphere
pin_length_mm: 3.984         # (calibrated)
membrane_sigma_mm: 1.9363    # (calibrated)
drape_length_mm: 2.3241      # decay length of the skin draping past an object's edge (0: no drape) (calibrated)
sample_spacing_mm: 0.75      # grid on which the object height under the pad is sampled
height_source: raster        # raster (signed-distance height map, no GL) | depth_camera (MuJoCo render)
output: pins                 # pins (TacTip camera image) | depth (pad indentation image, Tactile-Gym style)
image_size: [128, 128]
shear_max_mm: 0.45           # (chosen on the labelled taps among 0.12 over 0.075 mm, 0.45 over 1.0 mm, 1.0 over 2.0 mm)
shear_length_mm: 1.0         # (chosen with shear_max_mm)
shear_frame: yaw             # the sliding shear lags the motion across the table turned by yaw | sensor: the motion in the tilted sensor's frame (a tilted press slides across the contact)
shear_spread_mm: 0.0         # width over which the skin around the contact is dragged along by its shear (0: the contact's pins only)
gel_flow: 0.0                # the whole skin moves away from the pressed side by this times the indentation's first moment over π R³ (0: no gel flow)
skin_give: 0.25              # (chosen on the labelled taps among 0, 0.25, 0.45)
depth_offset_mm: 0.8         # (chosen on the labelled taps among 0, 0.8)
press_shear_mm: 0.189        # radial shear of a contacting pin while pressing (outward) or lifting (inward): the skin's hysteresis (calibrated)
press_shear_length_mm: 1.744 # vertical travel over which that shear builds up / reverses (calibrated)
edge_shear_mm: 0.0           # sideways shear of a contacting pin at an edge: towards the object while pressing, back while lifting
edge_shear_length_mm: 0.5    # vertical travel over which that shear builds up / reverses
release_length_mm: 0.0       # rise over which the skin lets go of the object on the way up (0: at once)
normal_push: 0.6884          # 0: skin lifted straight up by the uplift; 1: pushed along its inward normal (calibrated)
tilt_jitter_deg: 0.0         # random roll/pitch tilt per reset (collection sets ±1°)
noise_std: 3.0               # pixel noise (grey levels)
blur_px: 0.8
seed: 0
camera_height_mm: 55.0       # pinhole camera height above the pad tip (measured: the real rings are evenly spaced in the image)
dot_radius_mm: 0.45          # physical radius of a pin tip's white marker (measured: the real dots' 11 px at 128×128)
depth_max_mm: 6.0            # output: depth: indentation drawn as 255 (0 mm → 0)
brightness_gain: 1.0         # grey levels of the pin image (pad 25, dots 235) times this, plus the offset below
brightness_offset: 0.0
image_scale: 0.972           # the camera's focal length times this (measured: the outer ring at 56 px of 64)
image_rotation_deg: -19.5    # (read from the labelled taps)
