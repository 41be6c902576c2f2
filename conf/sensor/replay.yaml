# Plays back a recorded touchlab dataset (HDF5) frame by frame, tap by tap.
_target_: touchlab.sensor.replay.ReplaySensor
name: replay
path: ???            # the dataset file to play back, e.g. sensor.path=outputs/datasets/disk_train.h5
frame_index: null    # null: every stored frame of each tap; an int: only that frame of each tap
loop: false          # at the end: false raises an error, true starts again
