# Tap to a whole target pose along the sensor axis (src/touchlab/motion/axial.py): for the pose servo on a
# 3-D object, which sets the contact's depth below the surface itself.
_target_: touchlab.motion.axial.AxialTap
name: tap3d
retract_mm: 4.0        # the tap starts and ends this far back along the sensor axis from the target
press_s: 0.3           # in to the target over this long (frames at the robot's frame rate)
dwell_frames: 2        # frames holding the target (a lagging arm arrives)
contact_frames: 3      # frames around the deepest one handed to perception
