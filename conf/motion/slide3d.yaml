# Slide from contact pose to contact pose (src/touchlab/motion/axial.py): for the pose servo on a 3-D object;
# lowers along the sensor axis into the first target, backs out along it at the end.
_target_: touchlab.motion.axial.AxialSlide
name: slide3d
retract_mm: 4.0
frames_per_move: 5
dwell_frames: 2        # frames holding each target (a lagging arm arrives)
contact_frames: 2      # the last frames of each move handed to perception
