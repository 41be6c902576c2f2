"""collect's batched renderer and workers: the same bytes for any batch size and worker count, resumed or not,
within a grey level or two of the one-image path, and refused where it cannot render (real MuJoCo, tiny rig)."""
from __future__ import annotations

import math

import h5py
import numpy as np
import pytest

from test_follow import job_config
from touchlab.errors import TouchlabError
from touchlab.jobs import collect
from touchlab.jobs.collect_batch import tap_frame_poses
from touchlab.motion import Tap
from touchlab.object.disk import Disk
from touchlab.pose import Pose
from touchlab.robot.sim import SimRobot
from touchlab.sensor.tactip_sim import TactipSim
from touchlab.world import World

TINY = ["taps=12", "tracking.enabled=false", "preview_taps=0", "sensor.image_size=[48,48]"]


def collected(path, *overrides: str) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Collect TINY's 12 taps at ``path`` with ``overrides``; the file's images and label columns."""
    collect.run(job_config("collect", [*TINY, f"path={path}", *overrides]))
    return read(path)


def read(path) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    with h5py.File(path, "r") as f:
        return f["images"][:], {name: f["labels"][name][:] for name in f["labels"]}


def assert_same(a, b) -> None:
    """Two datasets' images and labels byte for byte."""
    assert a[0].shape == b[0].shape and np.array_equal(a[0], b[0])
    assert a[1].keys() == b[1].keys()
    for name in a[1]:
        assert np.array_equal(a[1][name], b[1][name]), name


@pytest.fixture(autouse=True)
def in_tmp(tmp_path, monkeypatch):
    """Run each collection in the test's folder (its run dir, where the preview goes)."""
    monkeypatch.chdir(tmp_path)


@pytest.mark.integration
def test_batched_and_parallel_collection_equals_its_serial_one_and_the_single_image_path(tmp_path, capsys):
    serial = collected(tmp_path / "serial.h5", "batch=1", "workers=1")
    parallel = collected(tmp_path / "parallel.h5", "batch=4", "workers=2")
    assert "4 taps per call (batch=4), 2 worker processes" in capsys.readouterr().out
    assert_same(serial, parallel)
    assert len(np.unique(serial[1]["r_mm"])) == 12  # twelve different taps, each with its own frames
    assert not np.array_equal(serial[0][0], serial[0][1])
    single = collected(tmp_path / "single.h5")  # the default one-image path: the same labels, pixels within 3
    assert single[1].keys() == serial[1].keys()
    for name in single[1]:
        assert np.array_equal(single[1][name], serial[1][name]), name
    difference = np.abs(single[0].astype(int) - serial[0])
    assert difference.max() <= 3 and difference.mean() < 0.25


@pytest.mark.integration
def test_parallel_workers_on_the_one_image_path_give_its_serial_bytes(tmp_path):
    assert_same(collected(tmp_path / "one.h5"), collected(tmp_path / "two.h5", "workers=2"))  # 2 blocks of 8


@pytest.mark.integration
def test_a_batched_collection_killed_mid_batch_resumes_to_the_uninterrupted_bytes(tmp_path):
    whole = collected(tmp_path / "whole.h5", "batch=4")
    path = tmp_path / "killed.h5"
    collected(path, "batch=4")
    with h5py.File(path, "r+") as f:  # as a kill after tap 5 leaves it: rows from n_complete on are not taps
        f["n_complete"][()] = 5
        f["images"][5:] = 0
    assert_same(whole, collected(path, "batch=4", "workers=2"))
    with h5py.File(path, "r+") as f:
        f["n_complete"][()] = 5
    with pytest.raises(TouchlabError, match="renderer"):  # one-image pixels are not batched ones: no mixing
        collected(path)


@pytest.mark.integration
def test_batch_refuses_what_it_cannot_render_before_writing(tmp_path):
    path = tmp_path / "refused.h5"
    with pytest.raises(TouchlabError, match=r"batch=4: .*sensor_randomization.*batch=null"):
        collected(path, "batch=4", "+sensor_randomization={membrane_sigma_mm:[1.4,2.2]}")
    with pytest.raises(TouchlabError, match=r"batch=4: motion=slide is not a tap"):
        collected(path, "batch=4", "motion=slide")
    with pytest.raises(TouchlabError, match="release_length_mm"):
        collected(path, "batch=4", "sensor.release_length_mm=0.5")
    assert not path.exists()


def test_tap_frame_poses_are_tap_runs_poses():
    """The worked-out poses of a tap (with and without a shear) are those ``Tap.run`` moves the sim robot through."""
    with World(Disk()) as world:
        robot, sensor, tap = SimRobot(world), TactipSim(world, image_size=(32, 32), noise_std=0.0), Tap()
        top = robot.surface_z
        contact = Pose(0.002, 0.05, 0.0, math.radians(2), math.radians(-1), math.radians(80))
        for depth, shear in ((None, None), (1.5e-3, Pose(1e-3, -0.5e-3, 0.2e-3, 0.0, 0.0, math.radians(3)))):
            result = tap.run(robot, sensor, contact, depth=depth, shear=shear)
            poses, read_index = tap_frame_poses(robot, tap, contact, depth, shear)
            assert read_index == result.read_index and len(poses) == len(result.poses)
            assert np.allclose(poses, [p.as_array() for p in result.poses], atol=1e-9, rtol=0)
            assert poses[:, 2].min() < top  # it presses into the object


def test_reproduce_reuses_datasets_collected_before_batch_and_workers_existed():
    """A collect step's request leaves out workers, and batch while null, so older cached datasets stay reused."""
    from touchlab.jobs.steps import collect_request

    default, parallel = job_config("collect", []), job_config("collect", ["workers=2"])
    assert "batch" not in collect_request(default)["config"] and "workers" not in collect_request(default)["config"]
    assert collect_request(default) == collect_request(parallel)
    assert collect_request(job_config("collect", ["batch=4"]))["config"]["batch"] == 4
