# The 127-pin TacTip skin on concentric rings (1 centre pin and 6·k pins on ring k = 1..6), as the standard
# Bristol TacTip: tactip_sim with pin_layout rings and every other key (camera, mechanics) as tactip_sim's.
_target_: touchlab.sensor.tactip_sim.TactipSim
name: tactip_sim_rings127
pad_radius_mm: 20.0
pin_rings: 6                 # rings around the centre pin: 1 + 3·n·(n+1) pins in either layout (6 → 127, 10 → 331)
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
shear_max_mm: 0.1188         # friction-limited shear of a contacting pin while sliding (calibrated)
shear_length_mm: 0.0752      # distance over which shear builds up / relaxes (first-order lag) (calibrated)
shear_frame: yaw             # the sliding shear lags the motion across the table turned by yaw | sensor: the motion in the tilted sensor's frame (a tilted press slides across the contact)
shear_spread_mm: 0.0         # width over which the skin around the contact is dragged along by its shear (0: the contact's pins only)
gel_flow: 0.0                # the whole skin moves away from the pressed side by this times the indentation's first moment over π R³ (0: no gel flow)
skin_give: 0.0               # share of a press the skin and gel take up before the membrane's face deforms (0: none; as an object's compliance)
depth_offset_mm: 0.0         # the pad presses this much less deep than its pose says (a rig whose depth zero lies above the first touch; negative: below)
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
camera_height_mm: 30.0       # pinhole camera height above the pad tip, inside the tip
dot_radius_mm: 0.6           # physical radius of a pin tip's white marker (dot size follows depth)
depth_max_mm: 6.0            # output: depth: indentation drawn as 255 (0 mm → 0)
brightness_gain: 1.0         # grey levels of the pin image (pad 25, dots 235) times this, plus the offset below
brightness_offset: 0.0
image_scale: 1.0             # the camera's focal length times this (1: the rest pins fill 0.9 of the half-image)
image_rotation_deg: 0.0      # in-plane rotation of the pin image about its centre (sensor +x towards +y)
