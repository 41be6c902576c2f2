"""Paired collection (``collect poses_from=``) and the calibration of tactip_sim against labelled images
(``touchlab calibrate-real``), on generated data: small sim datasets stand in for the real one."""
from __future__ import annotations

import h5py
import numpy as np
import pytest
from omegaconf import open_dict

from touchlab.config import compose
from touchlab.dataset import open_dataset
from touchlab.errors import TouchlabError
from touchlab.jobs import collect

SMALL = ["tracking.enabled=false", "task=surface_3d", "object=flat", "sensor.image_size=[48,48]", "preview_taps=0"]
SHEAR = "task.shear={shear_x:[-3,3],shear_y:[-3,3],shear_Rz:[-5,5]}"


def job_config(job: str, overrides: list[str]):
    """A job's composed config without the Hydra node, to call ``run(cfg)`` in-process."""
    cfg = compose(job, overrides)
    with open_dict(cfg):
        del cfg["hydra"]
    return cfg


def collected(path, *overrides: str):
    """Collect a small dataset at ``path`` in-process; its path."""
    return collect.run(job_config("collect", [*SMALL, f"path={path}", *overrides]))


def labels_of(path) -> dict[str, np.ndarray]:
    with h5py.File(path, "r") as f:
        return {name: f["labels"][name][:] for name in f["labels"]}


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    """Four drawn surface_3d taps with shear: the labelled taps paired collections take their poses from."""
    return collected(tmp_path_factory.mktemp("source") / "source.h5", "taps=4", SHEAR)


def test_a_paired_collection_keeps_the_sources_labels_and_remakes_its_images(tmp_path, source):
    """Every label is the source's; with the source's sensor each image is the source's too (same poses, same
    noise seeds), and with another sensor the images differ: tap i is the sim at the source's tap i."""
    same = collected(tmp_path / "same.h5", f"poses_from={source}", SHEAR)
    other = collected(tmp_path / "other.h5", f"poses_from={source}", SHEAR, "sensor.membrane_sigma_mm=3.5",
                      "taps=3")
    wanted = labels_of(source)
    for path, taps in ((same, 4), (other, 3)):
        got = labels_of(path)
        assert got.keys() == wanted.keys()
        for name in wanted:
            if wanted[name].dtype.kind == "f":
                np.testing.assert_allclose(got[name], wanted[name][:taps], rtol=0, atol=1e-9, err_msg=name)
            else:
                np.testing.assert_array_equal(got[name], wanted[name][:taps], err_msg=name)
    with open_dataset(source) as a, open_dataset(same) as b, open_dataset(other) as c:
        np.testing.assert_array_equal(b.load_images(), a.load_images())
        assert np.abs(c.load_images().astype(int) - a.load_images()[:3]).max() > 30
        assert c.attrs["config"].count(f"poses_from: {source}") == 1


def test_a_tap_built_from_its_labels_is_where_the_drawn_tap_was(source):
    """draw_target → tap_labels → the labels read back → target_from_values gives the drawn target again."""
    cfg = job_config("collect", [*SMALL, SHEAR])
    poses = collect.source_poses(cfg, source)
    assert len(poses) == 4
    for k in range(4):
        drawn, rebuilt = collect.draw_target(cfg, k), collect.tap_target(cfg, k, poses)
        for key in ("r", "theta", "roll", "pitch", "depth", "y"):
            assert getattr(rebuilt, key) == pytest.approx(getattr(drawn, key), abs=1e-12), key
        assert rebuilt.shear.keys() == drawn.shear.keys()
        assert all(rebuilt.shear[n] == pytest.approx(v, abs=1e-12) for n, v in drawn.shear.items())


def test_a_resumed_paired_collection_is_the_straight_one(tmp_path, source):
    """Tap i depends on i alone: 2 taps, then resumed to 4, equal 4 taps in one go."""
    collected(tmp_path / "resumed.h5", f"poses_from={source}", SHEAR, "taps=2")
    collected(tmp_path / "resumed.h5", f"poses_from={source}", SHEAR)
    collected(tmp_path / "straight.h5", f"poses_from={source}", SHEAR)
    with open_dataset(tmp_path / "resumed.h5") as a, open_dataset(tmp_path / "straight.h5") as b:
        assert len(a) == len(b) == 4
        np.testing.assert_array_equal(a.load_images(), b.load_images())
        for name in b.labels:
            np.testing.assert_array_equal(a.labels[name], b.labels[name])
    with pytest.raises(TouchlabError, match=r"collected with poses_from=.*source\.h5, not None"):
        collected(tmp_path / "resumed.h5", SHEAR, "taps=5")


def test_a_source_lacking_a_column_the_task_draws_is_refused_naming_it(tmp_path, source):
    unsheared = collected(tmp_path / "unsheared.h5", "taps=1")
    with pytest.raises(TouchlabError, match=r"has no label column shear_x, which task=surface_3d's shear draws"):
        collected(tmp_path / "p.h5", f"poses_from={unsheared}", SHEAR)
    with pytest.raises(TouchlabError, match=r"no label column pose_y.*task=surface_3d draws pose_y \(-2 to 2\)"):
        collect.source_poses(job_config("collect", [*SMALL, "task.ranges.pose_y=[-2,2]"]), unsheared)
    with pytest.raises(TouchlabError, match=r"varies shear_x, shear_y, shear_Rz, which task=surface_3d keeps at 0"):
        collected(tmp_path / "p.h5", f"poses_from={source}")
    with pytest.raises(TouchlabError, match=r"taps=5, but poses_from=.* holds 4 taps"):
        collected(tmp_path / "p.h5", f"poses_from={source}", SHEAR, "taps=5")
    with pytest.raises(TouchlabError, match=r"tilt_jitter_deg=1.0 sets a range to draw from, but poses_from="):
        collected(tmp_path / "p.h5", f"poses_from={source}", SHEAR, "tilt_jitter_deg=1")
    assert not (tmp_path / "p.h5").exists()
