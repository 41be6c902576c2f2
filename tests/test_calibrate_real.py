"""Paired collection (``collect poses_from=``) and the calibration of tactip_sim against labelled images
(``touchlab calibrate-real``), on generated data: small sim datasets stand in for the real one."""
from __future__ import annotations

import contextlib
from pathlib import Path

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
    """Collect a small dataset at ``path`` in-process, its run folder (the preview) beside it; its path."""
    with contextlib.chdir(Path(path).parent):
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
    with pytest.raises(TouchlabError, match=r"^poses_from=.*nothing\.h5 does not exist; pass a touchlab dataset"):
        collected(tmp_path / "p.h5", f"poses_from={tmp_path / 'nothing.h5'}", SHEAR)
    assert not (tmp_path / "p.h5").exists()


# ---------------------------------------------------------------- pin fields of images
def dots(centres: np.ndarray, shape=(128, 128), radius=1.9) -> np.ndarray:
    """A thresholded-looking pin image: white anti-aliased dots at sub-pixel ``centres`` (column, row)."""
    import cv2

    image = np.zeros(shape, np.uint8)
    for x, y in np.rint(centres * 16).astype(int):
        cv2.circle(image, (int(x), int(y)), int(radius * 16), 255, -1, cv2.LINE_AA, 4)
    return image


def lattice(spacing=7.0, radius=56.0) -> np.ndarray:
    rows = np.arange(-12, 13)
    x, y = np.meshgrid(rows * spacing, rows * spacing * np.sqrt(3) / 2)
    x = x + (np.arange(len(rows))[:, None] % 2) * spacing / 2
    points = np.column_stack([x.ravel(), y.ravel()])
    return points[np.hypot(*points.T) <= radius] + 63.5


def test_pins_are_found_and_tracked_through_a_smooth_displacement_of_most_of_a_spacing():
    """A press-like bump moving pins outward by up to 0.7 of their spacing: the coarse-to-fine tracking
    finds nearly every pin's displacement to a tenth of a pixel."""
    from touchlab.pin_images import pin_centroids, pin_spacing, track_pins

    rest = lattice()
    offset = rest - 63.5
    bump = 6.0 * np.exp(-np.sum(offset ** 2, 1) / (2 * 18.0 ** 2))[:, None] * offset / np.maximum(
        np.linalg.norm(offset, axis=1, keepdims=True), 1e-9) * np.minimum(np.linalg.norm(offset, axis=1,
                                                                                         keepdims=True) / 12, 1)
    found = pin_centroids(dots(rest), 60)
    assert len(found) == len(rest) and pin_spacing(found) == pytest.approx(7.0, abs=0.15)
    assert np.abs(np.sort(found, axis=0) - np.sort(rest, axis=0)).max() < 0.25  # the drawing's anti-aliasing
    moved = track_pins(found, pin_centroids(dots(rest + bump), 60), pin_spacing(found))
    tracked = ~np.isnan(moved[:, 0])
    order = np.argsort(found[:, 0] * 1000 + found[:, 1])
    truth = bump[np.argsort(rest[:, 0] * 1000 + rest[:, 1])][np.argsort(order)]
    assert tracked.mean() > 0.95 and np.linalg.norm(bump, axis=1).max() > 0.65 * 7.0
    assert np.median(np.linalg.norm(moved[tracked] - truth[tracked], axis=1)) < 0.15


def test_image_distances_are_zero_for_the_same_images_and_grow_with_the_difference():
    from touchlab.pin_images import ImageComparison

    rest = lattice()
    images = np.stack([dots(rest), dots(rest + [1.0, 0.0]), dots(rest + [0.0, -1.5])])
    compare = ImageComparison(50.0, 8.0, 2.0, (0,))
    same = compare.distances(compare.features(images), compare.features(images))
    assert same.pooled_field_error == 0.0 and same.mean_image == 0.0
    np.testing.assert_allclose(same.cosine[1:], 1.0)
    shifted = compare.features(np.stack([images[0], images[1], images[1]]))
    other = compare.distances(compare.features(images), shifted)
    assert other.cosine[2] == pytest.approx(0.0, abs=0.05) and other.image[2] > 0.01 and other.image[1] == 0.0
    # Σ|f − f_ref|² / Σ|f_ref|² per grid point: tap 1 matches, tap 2 misses by |(1, 0) − (0, −1.5)|² = 3.25,
    # against |(1, 0)|² + |(0, −1.5)|² = 3.25 of the reference
    assert other.pooled_field_error == pytest.approx(1.0, rel=0.05)


# ---------------------------------------------------------------- calibrate-real
LOOK = ["sensor.image_size=[160,160]", "sensor.pin_rings=8", "sensor.dot_radius_mm=0.4", "robot.frame_rate_hz=10",
        "preprocess={crop:[20,20,120,120],threshold:[31,5],circle_mask_radius:58,size:[64,64]}"]
COMPARE = ["compare.radius_px=27", "compare.grid_step_px=5", "compare.blur_px=1.5", "compare.rest_taps=3"]
TRUE_SIGMA_MM = 3.0  # the "real" taps' membrane σ; tactip_sim's is 1.94


@pytest.fixture(scope="module")
def real(tmp_path_factory):
    """Ten labelled taps rendered by a sim whose membrane σ is TRUE_SIGMA_MM, through a real-like preprocessing:
    a stand-in for a real dataset whose constants are known."""
    return collected(tmp_path_factory.mktemp("real") / "real.h5", "taps=10", SHEAR, "task.ranges.pose_z=[1,4]",
                     *LOOK, f"sensor.membrane_sigma_mm={TRUE_SIGMA_MM}")


def calibrate_real(tmp_path, monkeypatch, reference, *overrides: str) -> dict[str, float]:
    """``touchlab calibrate-real`` in-process against ``reference``, its run folder ``tmp_path``."""
    from touchlab.jobs import calibrate_real as job

    monkeypatch.chdir(tmp_path)
    return job.run(job_config("calibrate-real", [f"reference_path={reference}", "taps=10", "sensor=tactip_sim",
                                                 *LOOK, *COMPARE,
                                                 f"install_dir={tmp_path / 'mine'}", "shown_taps=2", *overrides]))


@pytest.mark.integration
def test_calibrate_real_recovers_the_membrane_sigma_the_images_were_made_with(tmp_path, monkeypatch, outputs, real):
    """From tactip_sim's σ (1.94 mm) the fit finds the σ of the images (3 mm) within 10 %, the distances fall,
    and the option written carries the fitted σ and the look the fit was made with; MLflow has the numbers."""
    import csv

    import mlflow
    from omegaconf import OmegaConf

    m = calibrate_real(tmp_path, monkeypatch, real, "fit=[membrane_sigma_mm]", "max_evaluations=20")
    assert m["fitted_membrane_sigma_mm"] == pytest.approx(TRUE_SIGMA_MM, rel=0.1)
    assert m["field_error_after"] < 0.5 * m["field_error_before"] and m["cosine_after"] > m["cosine_before"]
    assert m["image_distance_after"] < m["image_distance_before"] and m["objective_after"] < m["objective_before"]
    option = OmegaConf.load(tmp_path / "mine" / "sensor" / "tactip_sim_real.yaml")
    assert option.name == "tactip_sim_real" and option.membrane_sigma_mm == pytest.approx(
        round(m["fitted_membrane_sigma_mm"], 4))
    assert list(option.image_size) == [160, 160] and option.pin_rings == 8 and option.dot_radius_mm == 0.4
    installed = tmp_path / "mine" / "sensor" / "tactip_sim_real.yaml"
    assert (tmp_path / "tactip_sim_real.yaml").read_text() == installed.read_text()  # the run keeps the same option
    with open(tmp_path / "taps.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 10 and {"pose_z", "shear_x", "cosine_after", "image_distance_before"} <= set(rows[0])
    assert (tmp_path / "real_vs_sim.png").stat().st_size > 10_000
    mlflow.set_tracking_uri(f"sqlite:///{outputs}/mlflow.db")
    (run,) = mlflow.search_runs(experiment_names=["calibrate-real"], output_format="list")
    assert run.data.metrics["image_distance_after"] == pytest.approx(m["image_distance_after"])
    artifacts = {a.path for a in mlflow.MlflowClient().list_artifacts(run.info.run_id)}
    assert {"real_vs_sim.png", "taps.csv", "tactip_sim_real.yaml"} <= artifacts


@pytest.mark.integration
def test_calibrate_real_recovers_the_dot_size_from_the_blurred_images_alone(tmp_path, monkeypatch, real):
    m = calibrate_real(tmp_path, monkeypatch, real, "fit=[dot_radius_mm]", "sensor.dot_radius_mm=0.28",
                       f"sensor.membrane_sigma_mm={TRUE_SIGMA_MM}", "weights.pin_field=0", "max_evaluations=20",
                       "tracking.enabled=false", "install=false")
    assert m["fitted_dot_radius_mm"] == pytest.approx(0.4, rel=0.1)
    assert m["image_distance_after"] < 0.5 * m["image_distance_before"]


def test_calibrate_real_refuses_what_it_cannot_compare(tmp_path, monkeypatch, real):
    from touchlab.schema import check_config

    with pytest.raises(TouchlabError, match=r"^taps=201: must be at most 200"):
        check_config("calibrate-real", job_config("calibrate-real", ["reference_path=x", "taps=201"]))
    with pytest.raises(TouchlabError, match=r"fit lists 'pin_radius_mm', which is neither a number key of "
                                            r"sensor=tactip_sim_rings331 nor threshold_offset"):
        check_config("calibrate-real", job_config("calibrate-real", ["reference_path=x", "fit=[pin_radius_mm]"]))
    with pytest.raises(TouchlabError, match=r"taps=11, but reference_path=.*real\.h5 holds 10 taps"):
        calibrate_real(tmp_path, monkeypatch, real, "taps=11")
    with pytest.raises(TouchlabError, match=r"holds 64×64 images .* but preprocess.size=\[48, 48\]"):
        calibrate_real(tmp_path, monkeypatch, real, "preprocess.size=[48,48]")
    with pytest.raises(TouchlabError, match=r"^preprocess=null: calibrate-real compares"):
        calibrate_real(tmp_path, monkeypatch, real, "preprocess=null", "fit=[membrane_sigma_mm]")
    assert not (tmp_path / "taps.csv").exists()
