"""Concentric-ring pin layouts, the render keys of the simulated TacTip, and collect's per-tap domain
randomisation (its draws reproducible from (seed, tap index) and stored as rand_* columns)."""
from __future__ import annotations

import numpy as np
import pytest

from test_follow import job_config
from touchlab.config import compose
from touchlab.dataset import open_dataset
from touchlab.errors import TouchlabError
from touchlab.jobs import collect
from touchlab.pose import Pose
from touchlab.rig import build_rig
from touchlab.sensor.draw import BACKGROUND, DOT
from touchlab.sensor.pins import hex_lattice, on_hemisphere, ring_lattice
from touchlab.sensor.tactip_sim import TactipSim
from touchlab.world import World

MM = 1e-3


def ring_of(sensor: TactipSim, rings: int) -> np.ndarray:
    """Each pin's ring (0 = centre pin) from its polar angle on the pad (∝ ring index, the outer at 65°)."""
    polar = np.arccos(np.clip(sensor.lattice.normal[:, 2], -1, 1))
    return np.rint(polar / np.radians(65.0) * rings).astype(int)


@pytest.mark.parametrize("rings, pins", [(6, 127), (10, 331)])
def test_the_ring_layout_has_the_skins_pin_counts_on_circles(world: World, rings: int, pins: int) -> None:
    sensor = TactipSim(world, pin_layout="rings", pin_rings=rings, noise_std=0.0)
    assert sensor.pin_count == pins
    ring = ring_of(sensor, rings)
    assert np.bincount(ring).tolist() == [1] + [6 * k for k in range(1, rings + 1)]
    centre = np.array(sensor.image_shape[::-1], dtype=float) / 2 - 0.5
    image_radius = np.hypot(*(sensor.reference_pins - centre).T)
    pad_radius = np.hypot(sensor.lattice.base[:, 0], sensor.lattice.base[:, 1])
    for k in range(1, rings + 1):
        assert np.ptp(pad_radius[ring == k]) < 1e-12 and np.ptp(image_radius[ring == k]) < 1e-9  # circles
    assert np.all(np.diff([image_radius[ring == k][0] for k in range(rings + 1)]) > 0)
    assert abs(image_radius.max() - 0.9 * 64) < 1e-9  # the outer ring fills the image as the hex lattice does


def test_ring_pins_sets_each_rings_count_and_a_bad_one_names_the_key(world: World) -> None:
    sensor = TactipSim(world, pin_layout="rings", pin_rings=2, ring_pins=[8, 20])
    assert sensor.pin_count == 29
    np.testing.assert_allclose(np.hypot(*ring_lattice([8, 20]).T), [0] + [1] * 8 + [2] * 20, atol=1e-12)
    for kwargs, words in [({"pin_layout": "rings", "ring_pins": [6]}, "must list 6 positive whole numbers"),
                          ({"pin_layout": "rings", "pin_rings": 1, "ring_pins": [0]}, "ring_pins=\\[0\\]"),
                          ({"ring_pins": [6]}, "applies to pin_layout=rings only"),
                          ({"pin_layout": "spiral"}, "pin_layout='spiral' is not valid; choose one of: hex, rings")]:
        with pytest.raises(TouchlabError, match=words):
            TactipSim(world, **kwargs)


def test_the_hex_default_is_the_hexagonal_lattice_as_before(world: World) -> None:
    sensor = TactipSim(world)
    base, normal = on_hemisphere(hex_lattice(6), 20 * MM, 6, np.radians(65.0))
    np.testing.assert_array_equal(sensor.lattice.base, base)
    np.testing.assert_array_equal(sensor.lattice.normal, normal)
    explicit = TactipSim(world, pin_layout="hex", pin_jitter_mm=0.0, brightness_gain=1.0, brightness_offset=0.0,
                         image_scale=1.0, image_rotation_deg=0.0)
    np.testing.assert_array_equal(explicit.reference_pins, sensor.reference_pins)
    np.testing.assert_array_equal(explicit.reference_image(), sensor.reference_image())


def test_the_render_keys_move_scale_turn_and_brighten_the_pins(world: World) -> None:
    plain = TactipSim(world, noise_std=0.0, blur_px=0.0)
    centre = np.array([63.5, 63.5])
    scaled = TactipSim(world, noise_std=0.0, blur_px=0.0, image_scale=0.8)
    np.testing.assert_allclose(scaled.reference_pins - centre, 0.8 * (plain.reference_pins - centre), atol=1e-9)
    turned = TactipSim(world, noise_std=0.0, blur_px=0.0, image_rotation_deg=30.0)
    a = np.radians(30.0)
    x, y = (plain.reference_pins - centre).T * np.array([[1.0], [-1.0]])  # image y is down, sensor y up
    expected = np.column_stack([np.cos(a) * x - np.sin(a) * y, -(np.sin(a) * x + np.cos(a) * y)]) + centre
    np.testing.assert_allclose(turned.reference_pins, expected, atol=1e-9)
    bright = TactipSim(world, noise_std=0.0, blur_px=0.0, brightness_gain=0.5, brightness_offset=10.0)
    levels = bright.reference_image()
    assert levels.min() == round(0.5 * BACKGROUND + 10) and levels.max() == round(0.5 * DOT + 10)
    assert plain.reference_image().min() == BACKGROUND and plain.reference_image().max() == DOT


def test_pin_jitter_moves_each_pin_by_about_its_std_reproducibly_from_the_seed(world: World) -> None:
    plain = TactipSim(world)
    jittered = [TactipSim(world, pin_jitter_mm=0.2, seed=s) for s in (1, 1, 2)]
    offsets = [np.linalg.norm(j.lattice.base - plain.lattice.base, axis=1) / MM for j in jittered]
    np.testing.assert_array_equal(jittered[0].lattice.base, jittered[1].lattice.base)  # one seed, one skin
    assert not np.allclose(jittered[0].lattice.base, jittered[2].lattice.base)
    # a 2-D Gaussian of std 0.2 mm per axis: mean offset 0.2·sqrt(π/2) ≈ 0.25 mm (pins stay on the pad)
    assert 0.2 < offsets[0].mean() < 0.3 and offsets[0].max() < 1.5
    assert jittered[0].camera.focal_px == plain.camera.focal_px  # jitter moves pins, the camera stays
    np.testing.assert_allclose(np.linalg.norm(jittered[0].lattice.base - [0, 0, 20 * MM], axis=1), 20 * MM)


def test_the_ring_options_are_listed_and_build_their_skins() -> None:
    from touchlab.plugins import available_options

    assert {"tactip_sim_rings127", "tactip_sim_rings331"} <= set(available_options("sensor"))
    for option, pins in [("tactip_sim_rings127", 127), ("tactip_sim_rings331", 331)]:
        cfg = compose("collect", [f"sensor={option}", "object=flat", "task=surface_3d"])
        with build_rig(cfg) as rig:
            assert rig.sensor.pin_count == pins and rig.sensor.name == option


RANGES = ("sensor_randomization={dot_radius_mm:[0.4,0.7],pin_jitter_mm:[0.0,0.3],brightness_gain:[0.8,1.2],"
          "brightness_offset:[-10,10],image_scale:[0.95,1.05],image_rotation_deg:[-3,3],blur_px:[0.5,1.2],"
          "noise_std:[1,5],membrane_sigma_mm:[1.5,2.5],preprocess.threshold_offset:[-2,8]}")
PREPROCESS = "preprocess={threshold:[31,5],size:[64,64]}"
COLUMNS = ["rand_dot_radius_mm", "rand_pin_jitter_mm", "rand_brightness_gain", "rand_brightness_offset",
           "rand_image_scale", "rand_image_rotation_deg", "rand_blur_px", "rand_noise_std",
           "rand_membrane_sigma_mm", "rand_preprocess_threshold_offset"]


def collected(path, taps: int, *overrides: str) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Collect (or resume) ``taps`` randomised taps at ``path``; its images and rand_* columns."""
    collect.run(job_config("collect", [f"taps={taps}", f"path={path}", "tracking.enabled=false", "preview_taps=0",
                                       RANGES, PREPROCESS, *overrides]))
    with open_dataset(path) as data:
        return data.load_images(), {name: np.asarray(data.labels[name]) for name in COLUMNS}


@pytest.mark.integration
def test_randomised_collection_is_reproducible_from_seed_and_tap_and_stores_its_draws(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    images, drawn = collected(tmp_path / "a.h5", 4)
    again, drawn_again = collected(tmp_path / "b.h5", 4)
    collected(tmp_path / "c.h5", 2)
    resumed, drawn_resumed = collected(tmp_path / "c.h5", 4)  # stopped after 2 taps, resumed to 4
    np.testing.assert_array_equal(images, again)
    np.testing.assert_array_equal(images, resumed)
    for name in COLUMNS:
        np.testing.assert_array_equal(drawn[name], drawn_again[name])
        np.testing.assert_array_equal(drawn[name], drawn_resumed[name])
        assert len(np.unique(drawn[name])) == 4  # every tap draws its own value
    cfg = compose("collect", [RANGES, PREPROCESS])
    ranges = collect.randomization_ranges(cfg)
    for key, (lo, hi) in ranges.items():
        column = drawn["rand_" + key.replace(".", "_")]
        assert np.all((column >= lo) & (column <= hi))
        np.testing.assert_array_equal(column, [collect.draw_sensor(cfg, ranges, k)[key] for k in range(4)])
    other, _ = collected(tmp_path / "d.h5", 4, "seed=1")
    assert all(np.any(other[k] != images[k]) for k in range(4))


def test_each_draw_acts_on_the_taps_sensor_and_preprocessing() -> None:
    """The drawn constants build the tap's sensor (its own seed, so its own pin jitter) and threshold."""
    cfg = compose("collect", [RANGES, PREPROCESS, "object=flat", "task=surface_3d"])
    ranges = collect.randomization_ranges(cfg)
    with build_rig(cfg) as rig:
        process = collect.preprocessing(cfg)
        drawn = [collect.draw_sensor(cfg, ranges, k) for k in range(2)]
        sensors = [collect.randomized_sensor(cfg, rig, d, k) for k, d in enumerate(drawn)]
        for sensor, d in zip(sensors, drawn):
            assert sensor is not rig.sensor and sensor.camera.dot_radius == pytest.approx(d["dot_radius_mm"] * MM)
            assert collect.randomized_preprocessing(process, d).threshold_offset == d["preprocess.threshold_offset"]
        assert not np.allclose(sensors[0].lattice.base, sensors[1].lattice.base)
        only_threshold = {"preprocess.threshold_offset": 3.0}
        assert collect.randomized_sensor(cfg, rig, only_threshold, 0) is rig.sensor  # no rebuild for it
        assert collect.randomized_preprocessing(process, {}) is process


@pytest.mark.parametrize("overrides, words", [
    (["sensor_randomization={dot_size:[1,2]}"],
     "sensor_randomization.dot_size: not a key of sensor=tactip_sim; the keys it can vary are: pad_radius_mm, "),
    (["sensor_randomization={dot_size:[1,2]}"], "image_rotation_deg, "),
    (["sensor_randomization={dot_size:[1,2]}"], ", preprocess.threshold_offset"),
    (["sensor_randomization={preprocess.threshold_offset:[0,2]}"], "preprocess has no threshold"),
])
def test_a_bad_randomisation_key_names_the_valid_ones(overrides, words) -> None:
    with pytest.raises(TouchlabError, match=words.replace(".", r"\.")):
        collect.randomization_ranges(compose("collect", overrides))


def test_the_331_option_rendered_as_the_real_data_has_the_real_ring_layout() -> None:
    """scripts/compare_pin_layouts.py's measurement of the option's rest image through the real preprocessing:
    331 pins on 10 rings of 6·k, at the radii measured on the real taps nearest rest (1.0-1.7 mm deep;
    docs/design.md, "Pin layouts")."""
    import importlib.util

    from conftest import REPO

    spec = importlib.util.spec_from_file_location("compare_pin_layouts", REPO / "scripts" / "compare_pin_layouts.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    cfg = compose("collect", ["sensor=tactip_sim_rings331", "sensor.image_size=[420,420]", "object=flat",
                              "preprocess={threshold:[61,5],circle_mask_radius:196,size:[128,128]}"])
    with build_rig(cfg) as rig:
        centre = rig.object.contour.edge_pose(0, -rig.object.tap_inset, 0.0, 0.0)
        rig.world.set_sensor_pose(Pose(centre.x, centre.y, rig.object.surface_z() - 1.1 * MM))
        rig.sensor.reset(0)
        image = collect.preprocessing(cfg)(rig.sensor.read())  # pressed 1.1 mm into the flat, as the real taps
    layout = script.layout_of(image, 127, 2.0)
    assert len(layout.pins) == 331 and layout.ring_counts() == [1] + [6 * k for k in range(1, 11)]
    real = [6.6, 12.9, 18.5, 24.1, 29.3, 34.6, 40.0, 45.4, 50.9, 56.1]  # the real taps nearest rest (px)
    np.testing.assert_allclose(layout.ring_radii()[1:], real, atol=1.0)
    assert max(layout.ring_spread()) < 0.3 and 9 <= np.median(layout.areas) <= 13
