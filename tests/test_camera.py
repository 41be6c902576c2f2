"""The OpenCV camera backend on a generated video file, and its errors."""
import cv2
import numpy as np
import pytest

from touchlab.errors import TouchlabError
from touchlab.sensor.camera import CameraSensor
from touchlab.sensor.preprocess import Preprocess


@pytest.fixture
def video(tmp_path):
    """A 640×480 video of 12 frames whose brightness encodes the frame number."""
    path = tmp_path / "tactip.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, (640, 480))
    assert writer.isOpened()
    for k in range(12):
        frame = np.full((480, 640, 3), 10 * k + 20, np.uint8)
        cv2.circle(frame, (320, 240), 100, (255, 255, 255), -1)
        writer.write(frame)
    writer.release()
    return path


def test_camera_reads_a_video_file_as_128px_frames(video):
    with CameraSensor(str(video), crop=[160, 60, 320, 360]) as sensor:
        frames = []
        with pytest.raises(TouchlabError, match="the video ended after 12 frames"):
            while True:
                frames.append(sensor.read())
        assert sensor.image_shape == (128, 128)
    assert len(frames) == 12
    assert all(f.shape == (128, 128) and f.dtype == np.uint8 for f in frames)
    corners = [int(f[0, 0]) for f in frames]
    assert corners == sorted(corners) and corners[-1] - corners[0] > 80, corners
    assert frames[0][64, 64] > 240, "the bright disc sits in the middle of the crop"


def test_absent_device_and_missing_file_are_clear_errors(tmp_path):
    with pytest.raises(TouchlabError, match=r"camera device source=97 could not be opened"):
        CameraSensor(97)
    with pytest.raises(TouchlabError, match=r"video file source=.*nope.avi.* could not be opened"):
        CameraSensor(str(tmp_path / "nope.avi"))


def test_preprocessing_crops_subsamples_and_thresholds():
    frame = np.zeros((480, 640), np.uint8)
    frame[100:200, 300:400] = 200
    out = Preprocess.from_config([128, 128], crop=[300, 100, 100, 100])(frame)
    assert out.shape == (128, 128) and out.min() == 200
    binary = Preprocess.from_config([128, 128], threshold_block=11)(frame)
    assert set(np.unique(binary)) <= {0, 255}
    with pytest.raises(TouchlabError, match=r"threshold_block=4 must be 0 \(off\) or an odd number"):
        Preprocess.from_config([128, 128], threshold_block=4)
    with pytest.raises(TouchlabError, match=r"crop=\[600, 0, 100, 100\] lies outside the 640×480 frame"):
        Preprocess.from_config([128, 128], crop=[600, 0, 100, 100])(frame)


def test_the_source_is_a_device_index_or_a_video_path(video):
    from touchlab.config import check_overrides
    from touchlab.sensor.camera import parse_source

    assert parse_source(0) == 0 and parse_source("2") == 2 and parse_source(" 1 ") == 1
    assert parse_source("recording.mp4") == "recording.mp4" and parse_source("/dev/video0") == "/dev/video0"
    for bad in ("", "  ", None, True):
        with pytest.raises(TouchlabError, match="give a device index"):
            parse_source(bad)
    for source in ("recording.mp4", "0", "3", str(video)):  # the command line accepts both kinds
        check_overrides("collect", ["sensor=camera", f"sensor.source={source}"])
    with CameraSensor(str(video)) as sensor:
        assert sensor.source == str(video) and sensor.read().shape == (128, 128)


def test_camera_circle_mask_blacks_out_the_corners(video):
    with CameraSensor(str(video), crop=[160, 60, 320, 360], circle_mask_radius=40) as sensor:
        frame = sensor.read()
    assert frame[0, 0] == 0 and frame[64, 64] > 240
