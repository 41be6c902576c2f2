"""A real TacTip through OpenCV: a USB camera (device index) or a recorded video file."""
from __future__ import annotations

import time
from collections.abc import Sequence

import cv2
import numpy as np

from touchlab.errors import TouchlabError
from touchlab.sensor.base import SensorBackend
from touchlab.sensor.preprocess import Preprocess


def parse_source(source: int | str) -> int | str:
    """A camera source as OpenCV takes it: a device index (``0``, ``"2"``) or a video file path."""
    if isinstance(source, bool) or source is None:
        raise TouchlabError(f"sensor.source={source!r}: give a device index (0) or a video file path")
    if isinstance(source, int) or str(source).strip().isdigit():
        return int(source)
    text = str(source).strip()
    if not text:
        raise TouchlabError("sensor.source='': give a device index (0) or a video file path")
    return text


class CameraSensor(SensorBackend):
    """Frames from ``cv2.VideoCapture(source)``, preprocessed as the paper did (crop, grey, 128×128).

    ``source`` is a device index (``0``) or a video path. ``last_timestamp`` is the frame's time in
    seconds: the stream position for files, a monotonic clock for devices.
    """

    def __init__(self, source: int | str = 0, image_size: Sequence[int] = (128, 128),
                 crop: Sequence[int] | None = None, threshold_block: int = 0, threshold_offset: float = -5.0,
                 frame_size: Sequence[int] | None = None, name: str = "camera",
                 circle_mask_radius: int = 0) -> None:
        self.name = name
        self.preprocess = Preprocess.from_config(image_size, crop, threshold_block, threshold_offset,
                                                 circle_mask_radius)
        self.source = parse_source(source)
        self._is_device = isinstance(self.source, int)
        self._capture = cv2.VideoCapture(self.source)
        if not self._capture.isOpened():
            self._capture.release()
            kind = "camera device" if self._is_device else "video file"
            raise TouchlabError(f"sensor {name}: {kind} source={self.source!r} could not be opened; "
                                "check the device index (ls /dev/video*) or the file path")
        if frame_size is not None and self._is_device:
            width, height = (int(v) for v in frame_size)
            self._capture.set(cv2.CAP_PROP_FRAME_WIDTH, width)
            self._capture.set(cv2.CAP_PROP_FRAME_HEIGHT, height)
        self.frames_read = 0
        self.last_timestamp = float("nan")

    @property
    def image_shape(self) -> tuple[int, int]:
        return self.preprocess.size

    def read(self) -> np.ndarray:
        ok, frame = self._capture.read()
        if not ok or frame is None:
            what = "the camera stopped delivering frames" if self._is_device else "the video ended"
            raise TouchlabError(f"sensor {self.name}: {what} after {self.frames_read} frames (source={self.source!r})")
        self.frames_read += 1
        self.last_timestamp = (time.monotonic() if self._is_device
                               else self._capture.get(cv2.CAP_PROP_POS_MSEC) / 1e3)
        return self.preprocess(frame)

    def close(self) -> None:
        self._capture.release()
