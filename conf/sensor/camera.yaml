# A real TacTip camera through OpenCV (a USB device index or a video file), with the paper's
# preprocessing: crop to the pin region, grey, subsample to 128×128, optional adaptive threshold.
_target_: touchlab.sensor.camera.CameraSensor
name: camera
source: "0"               # a device index (0, 1, ...) or a video file path (recording.mp4)
frame_size: [640, 480]    # requested capture size (devices only)
crop: null                # [x, y, width, height] of the pin region in the captured frame
image_size: [128, 128]
threshold_block: 0        # 0 = off; odd block size for cv2.adaptiveThreshold
threshold_offset: -5.0
circle_mask_radius: 0     # 0 = off; pixels of the 128×128 image outside this radius become black
