# Tap: from start_above_mm above the surface straight down depth_mm and back, frames all the way
# (collect presses to each tap's drawn depth instead: the task's pose_z range).
_target_: touchlab.motion.tap.Tap
name: tap
start_above_mm: 1.5
depth_mm: 5.0
duration_s: 0.7        # down and up; ~20 frames at 30 fps
shear_duration_s: 0.3  # a tap with a shear perturbation (collect's task.shear) slides this long in contact
contact_frames: 7      # follow: frames around the peak, each predicted, predictions averaged (collect keeps its own frames_kept)
early_stop: true       # follow: stop taking frames once those after the peak are in (same frames; the lift is not rendered)
