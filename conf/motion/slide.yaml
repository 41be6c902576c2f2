# Slide: drop_mm down once (to 1.5 mm into the object), then every move at constant depth with
# frames taken during the move.
_target_: touchlab.motion.slide.Slide
name: slide
start_above_mm: 1.5
drop_mm: 3.0
frames_per_move: 5
contact_frames: 2      # follow: predictions averaged over the last frames of each move (where the sensor now is)
