"""A lagging, noisy fake arm with a timestamping camera: collect and follow pair each frame with the
pose at which it was taken (the measured pose at the frame's exposure), not the commanded one."""
from __future__ import annotations

import numpy as np
import pytest
from omegaconf import OmegaConf, open_dict

from touchlab.config import compose
from touchlab.dataset import open_dataset
from touchlab.follow import FollowSettings, follow
from touchlab.perception.oracle import OraclePerception
from touchlab.motion import Tap, peak_frames
from touchlab.object.disk import Disk
from touchlab.policy.servo import ServoPolicy
from touchlab.pose import Pose
from touchlab.robot.fake import BENCHES, FakeArm, FakeCamera

MM = 1e-3
NOISE_MM = 0.01
PAIRED_MM = 0.05   # a frame's pose within this of the truth at its exposure (5 noise std)
LAG_MM = 0.3       # the commanded pose is at least this far from the truth at some frame of a tap
STALE_MM = 0.15    # and the newest report when a frame arrives (15 ms old at 14 mm/s: 0.21 mm)
DISTINCT_MM = 2 * PAIRED_MM  # a label from the commanded pose would be at least this far off


def taps_in(camera: FakeCamera) -> dict[int, list[tuple[float, np.ndarray]]]:
    """The camera's log grouped by tap (reset count): [(exposure time, frame), ...]."""
    groups: dict[int, list[tuple[float, np.ndarray]]] = {}
    for tap, stamp, frame in camera.log:
        groups.setdefault(tap, []).append((stamp, frame))
    return groups


def test_tap_frames_are_paired_with_the_pose_at_their_exposure(disk: Disk) -> None:
    arm = FakeArm(bench="tap", surface_z_mm=disk.surface_z() / MM, noise_mm=NOISE_MM)
    camera = FakeCamera(bench="tap")
    contact = disk.contour.edge_pose(disk.contour.index_facing(np.pi / 2), 0.0, 0.0)
    commanded, reported = [], []
    moves, read = arm.move_linear, camera.read

    def recording(target: Pose, duration: float):  # noqa: ANN202 - keeps the commanded waypoints
        for pose in moves(target, duration):
            commanded.append(pose)
            yield pose

    def reading() -> np.ndarray:  # keeps the newest pose report at the moment each frame arrives
        frame = read()
        reported.append(arm.pose)
        return frame

    arm.move_linear, camera.read = recording, reading
    camera.reset()
    result = Tap(depth_mm=5.0, start_above_mm=1.5).run(arm, camera, contact)
    stamps = [stamp for _, stamp, _ in camera.log]
    assert len(stamps) == len(result.poses) == len(commanded) + 1 == len(reported)
    assert np.all(np.diff(stamps) > 0) and arm.clock > stamps[-1]  # moves took (simulated) time
    truth = np.array([arm.true_pose_at(t).z for t in stamps])
    np.testing.assert_allclose([p.z for p in result.poses], truth, atol=PAIRED_MM * MM)
    # pairing with the commanded pose, or with the newest report when the frame arrived, would be wrong
    assert np.abs(np.array([p.z for p in commanded]) - truth[1:]).max() > LAG_MM * MM
    assert np.abs(np.array([p.z for p in reported]) - truth).max() > STALE_MM * MM


def test_collect_labels_each_tap_with_the_measured_depth_at_its_peak_frame(outputs, monkeypatch) -> None:  # noqa: ANN001
    from touchlab.jobs.collect import kept_frames, run

    monkeypatch.chdir(outputs.parent)  # outside Hydra the preview goes to the working directory

    taps = 4
    cfg = compose("collect", [f"taps={taps}", "dataset=fake", "tracking.enabled=false", "preview_taps=2"])
    disk_top_mm = float(cfg.object.height_mm)
    with open_dict(cfg):
        del cfg["hydra"]  # run(cfg) in-process, outside a Hydra app
        cfg.robot = OmegaConf.create({"_target_": "touchlab.robot.fake.FakeArm", "name": "fake",
                                      "bench": "collect", "surface_z_mm": disk_top_mm, "noise_mm": NOISE_MM})
        cfg.sensor = OmegaConf.create({"_target_": "touchlab.robot.fake.FakeCamera", "name": "fake_camera",
                                       "bench": "collect"})
    path = run(cfg)
    bench = BENCHES["collect"]
    groups = taps_in(bench.cameras[0])
    with open_dataset(path) as data:
        stored = np.asarray(data.labels["depth_mm"])
    assert len(stored) == taps
    truth, commanded_peak = [], []
    tap = Tap(**{k: v for k, v in cfg.motion.items() if k not in ("_target_", "name")})
    for k in range(taps):
        stamps, frames = zip(*groups[k + 2])  # group 1: the reference image; tap k resets into group k + 2
        _, peak = peak_frames(np.stack(frames), kept_frames(cfg)[1], return_peak=True)
        truth.append(disk_top_mm - bench.arm.true_pose_at(stamps[peak]).z / MM)
        steps = (len(frames) - 1) // 2
        fraction = peak / steps if peak <= steps else 2 - peak / steps
        commanded_peak.append(fraction * tap.depth / MM - tap.start_above / MM)
    np.testing.assert_allclose(stored, truth, atol=PAIRED_MM)
    assert np.abs(np.array(commanded_peak) - truth).min() > DISTINCT_MM  # the commanded depth is not the label


def test_follow_records_each_step_at_the_pose_its_frames_were_taken(disk: Disk) -> None:
    arm = FakeArm(bench="follow", surface_z_mm=disk.surface_z() / MM, noise_mm=NOISE_MM)
    camera = FakeCamera(bench="follow")
    result = follow(arm, camera, disk.contour, Tap(), OraclePerception(disk.contour), ServoPolicy(),
                    FollowSettings(max_steps=5))
    groups = taps_in(camera)
    assert len(result.records) == 5
    for record in result.records:
        stamps, frames = zip(*groups[record.step + 1])
        _, peak = peak_frames(np.stack(frames), 7, return_peak=True)
        true = arm.true_pose_at(stamps[peak])
        np.testing.assert_allclose(record.pose.as_array()[:3], true.as_array()[:3], atol=PAIRED_MM * MM)
    xy = np.array([record.pose.xy for record in result.records])
    assert np.linalg.norm(np.diff(xy, axis=0), axis=1) == pytest.approx(3 * MM, abs=0.2 * MM)
