# Tap: from start_above_mm above the surface straight down depth_mm and back, frames all the way.
_target_: touchlab.motion.Tap
name: tap
start_above_mm: 1.5
depth_mm: 5.0
duration_s: 0.7        # down and up; ~20 frames at 30 fps
