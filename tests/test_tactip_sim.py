"""Physics of the fast simulated TacTip on the real disk in a real MuJoCo world (no mocks)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from touchlab.errors import TouchlabError
from touchlab.object.disk import Disk
from touchlab.pose import Pose
from touchlab.sensor.tactip_sim import TactipSim
from touchlab.world import World

MM = 1e-3
EDGE_ANGLE = np.pi / 2  # the disk's 12 o'clock edge: outward normal along +y


def edge_pose(disk: Disk, r: float, theta: float, depth: float) -> Pose:
    """Sensor r off the 12 o'clock edge, turned θ, pad tip ``depth`` below the top (the collect convention)."""
    n = np.array([np.cos(EDGE_ANGLE), np.sin(EDGE_ANGLE)])
    x, y = (disk.radius + r) * n
    return Pose(x, y, disk.surface_z() - depth, yaw=EDGE_ANGLE + theta)


def press(sensor: TactipSim, world: World, pose: Pose) -> np.ndarray:
    """A fresh static contact (no shear history) at ``pose``; returns the frame."""
    sensor.reset()
    world.set_sensor_pose(pose)
    return sensor.read()


def displacement(sensor: TactipSim) -> np.ndarray:
    """Pin displacement of the last frame in sensor-frame axes (pixels): (+x right, +y up)."""
    d = sensor.last_pins - sensor.reference_pins
    return np.stack([d[:, 0], -d[:, 1]], axis=1)


def mean_displacement(sensor: TactipSim) -> float:
    return float(np.linalg.norm(displacement(sensor), axis=1).mean())


def test_lattice_has_127_pins_inside_the_image(world: World) -> None:
    sensor = TactipSim(world)
    assert sensor.reference_pins.shape == (127, 2)
    assert sensor.image_shape == (128, 128)
    assert sensor.reference_pins.min() > 2 and sensor.reference_pins.max() < 126


def test_no_contact_gives_the_reference_image(world: World, disk: Disk) -> None:
    quiet = TactipSim(world, noise_std=0.0)
    above = edge_pose(disk, 0.0, 0.0, -2 * MM)
    image = press(quiet, world, above)
    assert image.dtype == np.uint8 and image.shape == (128, 128)
    np.testing.assert_array_equal(image, quiet.reference_image())
    np.testing.assert_allclose(quiet.last_pins, quiet.reference_pins, atol=1e-9)
    noisy = TactipSim(world, noise_std=3.0)
    diff = press(noisy, world, above).astype(float) - quiet.reference_image()
    assert 2.0 < diff.std() < 4.0 and abs(diff.mean()) < 0.3


def test_deeper_press_moves_pins_further(world: World, disk: Disk) -> None:
    sensor = TactipSim(world, noise_std=0.0)
    means = []
    for depth in (0.5, 1.5, 2.5, 3.5, 4.5):
        press(sensor, world, edge_pose(disk, -3 * MM, 0.0, depth * MM))
        means.append(mean_displacement(sensor))
    assert np.all(np.diff(means) > 0.05), means
    assert means[-1] > 1.0  # pixels


def test_edge_angle_is_recovered_from_the_displacement_field(world: World, disk: Disk) -> None:
    """The displacement-weighted pin centroid points at the object, i.e. at sensor angle π − θ."""
    sensor = TactipSim(world, noise_std=0.0)
    pos = np.stack([sensor.reference_pins[:, 0] - 63.5, 63.5 - sensor.reference_pins[:, 1]], axis=1)
    for r in (-3 * MM, 0.0, 3 * MM):
        for theta_deg in np.linspace(-45, 45, 7):
            press(sensor, world, edge_pose(disk, r, np.radians(theta_deg), 3.5 * MM))
            weight = np.linalg.norm(displacement(sensor), axis=1)
            cx, cy = (weight[:, None] * pos).sum(axis=0)
            estimate = np.degrees(np.angle(np.exp(1j * (np.pi - np.arctan2(cy, cx)))))
            assert abs(estimate - theta_deg) < 5.0, (r, theta_deg, estimate)


def test_object_is_on_the_left_at_theta_zero(world: World, disk: Disk) -> None:
    sensor = TactipSim(world, noise_std=0.0)
    press(sensor, world, edge_pose(disk, 0.0, 0.0, 3 * MM))
    x, y = sensor.lattice.base[:, 0], sensor.lattice.base[:, 1]
    over_object = (x < -3 * MM) & (np.hypot(x, y) < 8 * MM)
    assert sensor.last_uplift[over_object].mean() > 1.5 * MM
    assert sensor.last_uplift[x > 4 * MM].max() < 0.05 * MM
    # ...and the image agrees: the pins displaced most are in the left half.
    moved = np.linalg.norm(displacement(sensor), axis=1) > 1.0
    assert moved.sum() > 10 and np.all(sensor.reference_pins[moved, 0] < 64 + 8)


def _neighbour_pairs(sensor: TactipSim) -> tuple[np.ndarray, np.ndarray]:
    base = sensor.lattice.base
    dist = np.linalg.norm(base[:, None] - base[None], axis=2)
    np.fill_diagonal(dist, np.inf)
    i, j = np.nonzero(dist < 1.3 * dist.min())
    return i[i < j], j[i < j]


def test_pins_spread_over_the_contact_side(world: World, disk: Disk) -> None:
    """Paper Fig. 4: "the angle is visible from the broader pin spacing above the edge"."""
    sensor = TactipSim(world, noise_std=0.0)
    i, j = _neighbour_pairs(sensor)
    mid = (sensor.lattice.base[i, :2] + sensor.lattice.base[j, :2]) / 2
    for r in (-3 * MM, 0.0, 3 * MM):
        press(sensor, world, edge_pose(disk, r, 0.0, 3.5 * MM))
        now = np.linalg.norm(sensor.last_pins[i] - sensor.last_pins[j], axis=1)
        rest = np.linalg.norm(sensor.reference_pins[i] - sensor.reference_pins[j], axis=1)
        ratio = now / rest
        object_side = (mid[:, 0] < -r) & (np.hypot(mid[:, 0], mid[:, 1]) < 11 * MM)
        free_side = mid[:, 0] > -r + 4 * MM
        assert ratio[object_side].mean() > 1.1, r
        assert abs(ratio[free_side].mean() - 1.0) < 0.02, r


@pytest.mark.parametrize("direction", [(1, 0), (-1, 0), (0, 1), (0, -1)])
def test_sliding_shears_contacting_pins_against_the_motion(world: World, disk: Disk, direction) -> None:
    sensor = TactipSim(world, noise_std=0.0)
    d = np.array(direction, dtype=float)
    start = edge_pose(disk, -4 * MM, 0.0, 1.5 * MM)
    press(sensor, world, start)
    c, s = np.cos(start.yaw), np.sin(start.yaw)
    step = 3 * MM / 5
    pose = start
    for _ in range(5):  # 3 mm in the sensor frame's direction d, five frames
        pose = pose.moved(x=pose.x + step * (c * d[0] - s * d[1]), y=pose.y + step * (s * d[0] + c * d[1]))
        world.set_sensor_pose(pose)
        sensor.read()
    slid = sensor.last_pins.copy()
    contact = sensor.last_uplift > 0.2 * MM
    assert contact.sum() > 10
    assert np.all(sensor.shear[contact] @ d < -0.5 * MM)
    press(sensor, world, pose)  # the same pose reached by a tap
    shift = slid - sensor.last_pins
    shift_xy = np.stack([shift[:, 0], -shift[:, 1]], axis=1)
    assert np.all(shift_xy[contact] @ d < 0), shift_xy[contact] @ d
    assert float(np.mean(shift_xy[contact] @ d)) < -1.0  # pixels


def test_a_vertical_tap_gives_no_shear(world: World, disk: Disk) -> None:
    sensor = TactipSim(world, noise_std=0.0)
    pose = edge_pose(disk, -2 * MM, 0.3, -1.5 * MM)
    press(sensor, world, pose)
    for depth in np.linspace(-1.5, 3.5, 11):
        world.set_sensor_pose(pose.moved(z=disk.surface_z() - depth * MM))
        sensor.read()
    assert np.abs(sensor.shear).max() == 0.0
    tapped = sensor.last_pins.copy()
    press(sensor, world, pose.moved(z=disk.surface_z() - 3.5 * MM))
    np.testing.assert_allclose(tapped, sensor.last_pins)


def test_pressing_shears_the_contact_outward_and_lifting_inward(world: World, disk: Disk) -> None:
    """press_shear_mm > 0: at 2 mm deep a tap's way down has its contacting pins further out than its way up."""
    pose = edge_pose(disk, 0.0, 0.0, -1.5 * MM)
    down_depths, up_depths = np.arange(-1.0, 3.75, 0.5), np.arange(3.0, -1.75, -0.5)
    seen = {}
    for shear in (0.0, 0.3):
        sensor = TactipSim(world, noise_std=0.0, press_shear_mm=shear, press_shear_length_mm=0.5)
        press(sensor, world, pose)
        for way, depths in (("down", down_depths), ("up", up_depths)):
            for depth in depths:
                world.set_sensor_pose(pose.moved(z=disk.surface_z() - depth * MM))
                image = sensor.read()
                if np.isclose(depth, 2.0):
                    contact = (sensor.last_uplift > 0.2 * MM) & sensor.outward.any(axis=1)  # the centre pin has no outward
                    radial = np.sum(sensor.press_shear * sensor.outward, axis=1)
                    seen[shear, way] = (sensor.last_pins.copy(), radial, contact)
        assert not sensor.press_shear.any()  # lifted clear: no contact, no shear
        np.testing.assert_array_equal(image, sensor.reference_image())
    np.testing.assert_allclose(seen[0.0, "down"][0], seen[0.0, "up"][0])  # no hysteresis without it
    _, down, contact = seen[0.3, "down"]
    _, up, _ = seen[0.3, "up"]
    assert contact.sum() >= 7
    assert np.all(down[contact] > 0.2 * MM) and np.all(up[contact] < -0.2 * MM)  # towards ±0.3 mm, lagging over 0.5 mm
    assert np.abs(seen[0.3, "down"][0] - seen[0.3, "up"][0]).max() > 1.0  # pixels


def test_dots_look_larger_with_longer_pins_and_scale_with_the_dot_radius(world: World) -> None:
    """The rest dots' size in pixels follows dot_radius_mm and the pins' height (their tips nearer the camera)."""
    base = TactipSim(world, pin_length_mm=3.0).reference_dot_radii
    assert TactipSim(world, pin_length_mm=3.0, dot_radius_mm=0.3).reference_dot_radii == pytest.approx(base / 2)
    assert np.mean(TactipSim(world, pin_length_mm=4.0).reference_dot_radii) > 1.02 * np.mean(base)
    assert base.shape == (127,) and base.min() > 1.0


def test_the_contact_asymmetry_points_at_the_object_side_of_an_edge_and_vanishes_inside(world: World,
                                                                                       disk: Disk) -> None:
    """At an edge turned θ the indentation's centroid lies towards the object (sensor −n); well inside, none."""
    sensor = TactipSim(world, noise_std=0.0)
    theta = math.radians(30.0)
    object_side = -np.array([math.cos(theta), -math.sin(theta)])  # −n in the sensor frame
    sizes = []
    for r in (-3.0 * MM, 0.0, 3.0 * MM):
        asymmetry = sensor.contact_asymmetry(sensor.indentation(edge_pose(disk, r, theta, 2.0 * MM)))
        assert asymmetry @ object_side > 0.99 * np.linalg.norm(asymmetry)  # the direction
        sizes.append(np.linalg.norm(asymmetry))
    assert 0.3 < sizes[0] < sizes[1] <= 1.0 and sizes[2] == pytest.approx(1.0)  # grows as the edge cuts further in
    inside = sensor.indentation(edge_pose(disk, -30.0 * MM, theta, 2.0 * MM))
    assert inside.any() and np.linalg.norm(sensor.contact_asymmetry(inside)) < 0.02
    assert not sensor.contact_asymmetry(np.zeros_like(inside)).any()


def test_an_edge_shears_the_contact_towards_the_object_pressing_and_back_lifting(world: World, disk: Disk) -> None:
    """edge_shear_mm > 0: at 2 mm deep a tap's contacting pins are sheared towards the object on the way
    down and towards the free side on the way up, lagging over edge_shear_length; lifted clear, none."""
    theta = math.radians(30.0)
    normal = np.array([math.cos(theta), -math.sin(theta)])  # the edge's outward normal, sensor frame
    pose = edge_pose(disk, 0.0, theta, -1.5 * MM)
    seen = {}
    for shear in (0.0, 0.3):
        sensor = TactipSim(world, noise_std=0.0, edge_shear_mm=shear, edge_shear_length_mm=0.5)
        press(sensor, world, pose)
        for way, depths in (("down", np.arange(-1.0, 3.75, 0.5)), ("up", np.arange(3.0, -1.75, -0.5))):
            for depth in depths:
                world.set_sensor_pose(pose.moved(z=disk.surface_z() - depth * MM))
                image = sensor.read()
                if np.isclose(depth, 2.0):
                    seen[shear, way] = (sensor.last_pins.copy(), sensor.edge_shear @ normal,
                                        sensor.last_uplift > 0.2 * MM)
        assert not sensor.edge_shear.any()
        np.testing.assert_array_equal(image, sensor.reference_image())
    np.testing.assert_allclose(seen[0.0, "down"][0], seen[0.0, "up"][0])  # none without it
    _, down, contact = seen[0.3, "down"]
    _, up, _ = seen[0.3, "up"]
    assert contact.sum() >= 7
    assert np.all(down[contact] < -0.2 * MM) and np.all(up[contact] > 0.2 * MM)  # towards ∓0.3 mm along n
    moved = (seen[0.3, "up"][0] - seen[0.3, "down"][0])[contact]
    assert np.mean(moved[:, 0]) > 1.0 and np.mean(moved[:, 1]) > 0.3  # image: +n is right and, at θ = 30°, down


def test_a_release_lag_keeps_the_way_up_pressed_harder_than_the_way_down(world: World, disk: Disk) -> None:
    """release_length_mm > 0: on the way up each frame keeps exp(−rise/ℓ) of the last frame's extra uplift."""
    pose = edge_pose(disk, -3.0 * MM, 0.0, -1.5 * MM)
    down, up = np.arange(-1.0, 3.75, 0.5), np.arange(3.0, -1.75, -0.5)
    uplift = {}
    for lag in (0.0, 0.5):
        sensor = TactipSim(world, noise_std=0.0, release_length_mm=lag)
        press(sensor, world, pose)
        for way, depths in (("down", down), ("up", up)):
            for depth in depths:
                world.set_sensor_pose(pose.moved(z=disk.surface_z() - depth * MM))
                image = sensor.read()
                uplift[lag, way, round(float(depth), 1)] = sensor.last_uplift.copy()
        np.testing.assert_array_equal(image, sensor.reference_image())  # lifted clear: the skin is free
    np.testing.assert_allclose(uplift[0.0, "down", 2.0], uplift[0.0, "up", 2.0])  # no lag: no hysteresis
    np.testing.assert_allclose(uplift[0.5, "down", 2.0], uplift[0.0, "down", 2.0])  # pressing follows at once
    keep = math.exp(-0.5 / 0.5)  # 0.5 mm of rise per frame over a 0.5 mm lag
    expected = uplift[0.0, "up", 2.0] + keep * (uplift[0.5, "up", 2.5] - uplift[0.0, "up", 2.0])
    np.testing.assert_allclose(uplift[0.5, "up", 2.0], expected, rtol=1e-5, atol=1e-9)
    assert (uplift[0.5, "up", 2.0] - uplift[0.0, "up", 2.0]).max() > 0.1 * MM


def test_sliding_hands_the_press_and_edge_shears_over_to_the_sliding_shear(world: World, disk: Disk) -> None:
    """The press and edge shears fade over shear_length of horizontal travel; a vertical move keeps them."""
    pose = edge_pose(disk, -3.0 * MM, 0.0, -1.5 * MM)
    sensor = TactipSim(world, noise_std=0.0, press_shear_mm=0.3, press_shear_length_mm=0.5, shear_length_mm=0.5,
                       edge_shear_mm=0.2)
    press(sensor, world, pose)
    bottom = pose.moved(z=disk.surface_z() - 2.0 * MM)
    for z in np.linspace(pose.z, bottom.z, 8):
        world.set_sensor_pose(pose.moved(z=float(z)))
        sensor.read()
    pressed, edge = np.abs(sensor.press_shear).max(), np.abs(sensor.edge_shear).max()
    assert pressed > 0.2 * MM and edge > 0.05 * MM
    world.set_sensor_pose(bottom)
    sensor.read()  # no motion: nothing fades
    assert np.abs(sensor.press_shear).max() == pytest.approx(pressed)
    world.set_sensor_pose(bottom.moved(x=bottom.x + 0.5 * MM))
    sensor.read()
    assert np.abs(sensor.press_shear).max() == pytest.approx(pressed * math.exp(-1.0), rel=0.02)  # one shear length
    assert np.abs(sensor.edge_shear).max() == pytest.approx(edge * math.exp(-1.0), rel=0.02)
    for k in range(2, 8):
        world.set_sensor_pose(bottom.moved(x=bottom.x + 0.5 * MM * k))
        sensor.read()
    assert np.abs(sensor.press_shear).max() < 0.01 * pressed and np.abs(sensor.edge_shear).max() < 0.01 * edge
    assert np.abs(sensor.shear).max() > 0.5 * sensor.shear_max


def test_same_seed_same_images_different_seed_different_noise(world: World, disk: Disk) -> None:
    sensor = TactipSim(world, noise_std=3.0, tilt_jitter_deg=1.0)
    pose = edge_pose(disk, 0.0, 0.2, 3 * MM)

    def frames(seed: int) -> tuple[np.ndarray, tuple[float, float]]:
        sensor.reset(seed)
        world.set_sensor_pose(pose)
        return np.stack([sensor.read() for _ in range(3)]), sensor.tilt

    a, tilt_a = frames(7)
    b, tilt_b = frames(7)
    c, tilt_c = frames(8)
    np.testing.assert_array_equal(a, b)
    assert tilt_a == tilt_b and tilt_a != tilt_c
    assert all(abs(t) <= np.radians(1.0) for t in tilt_a + tilt_c)
    assert np.abs(a.astype(int) - c).mean() > 1.0
    assert np.abs(a[0].astype(int) - a[1]).mean() > 1.0  # successive frames get fresh noise


def test_depth_camera_agrees_with_raster(world: World, disk: Disk) -> None:
    raster = TactipSim(world, noise_std=0.0, height_source="raster")
    camera = TactipSim(world, noise_std=0.0, height_source="depth_camera")
    for r, theta, depth in [(-4, 0.0, 3.5), (0, 0.5, 3.0), (3, -0.6, 4.0), (6, 0.2, 2.5)]:
        pose = edge_pose(disk, r * MM, theta, depth * MM)
        press(raster, world, pose)
        press(camera, world, pose)
        a, b = mean_displacement(raster), mean_displacement(camera)
        assert abs(a - b) < 0.1 * a, (r, a, b)


def test_depth_output_is_the_indentation_field(world: World, disk: Disk) -> None:
    sensor = TactipSim(world, noise_std=0.0, blur_px=0.0, output="depth", depth_max_mm=5.0)
    image = press(sensor, world, edge_pose(disk, 0.0, 0.0, 3.0 * MM))
    assert image.shape == (128, 128) and image.dtype == np.uint8
    assert abs(int(image.max()) - round(3.0 / 5.0 * 255)) <= 3  # deepest penetration at the tip
    assert image[:, :54].mean() > 5 and image[:, 74:].max() == 0  # object on the left (x < 0)
    assert press(sensor, world, edge_pose(disk, 0.0, 0.0, -1 * MM)).max() == 0


def test_compliant_object_is_indented_less(world: World, disk: Disk) -> None:
    soft = Disk(name="soft_disk", compliance=0.5)  # a collection's `+object.compliance=0.5`
    rigid_sensor = TactipSim(world, noise_std=0.0)
    with World(soft) as soft_world:
        soft_sensor = TactipSim(soft_world, noise_std=0.0)
        pose = edge_pose(disk, -3 * MM, 0.0, 3 * MM)
        press(rigid_sensor, world, pose)
        press(soft_sensor, soft_world, pose)
        assert soft_sensor.last_uplift.max() < 0.7 * rigid_sensor.last_uplift.max()


@pytest.mark.parametrize("key, value, words", [
    ("pad_radius_mm", -20.0, "pad_radius_mm=-20.0"),
    ("pin_rings", 0, "pin_rings=0"),
    ("image_size", [0, 128], "image_size=0"),
    ("height_source", "laser", "height_source='laser'"),
    ("membrane_sigma_mm", 0.0, "membrane_sigma_mm=0.0"),
    ("noise_std", -1.0, "noise_std=-1.0"),
])
def test_bad_config_names_the_key(world: World, key: str, value, words: str) -> None:
    with pytest.raises(TouchlabError, match=words.replace("[", r"\[").replace("(", r"\(")) as info:
        TactipSim(world, **{key: value})
    assert "allowed" in str(info.value) or "choose" in str(info.value)


def test_normal_push_moves_the_skin_along_its_inward_normal(world: World, disk: Disk) -> None:
    """With normal_push = 1 a contact at the side of the pad pushes its pins towards the axis."""
    pose = edge_pose(disk, 6 * MM, 0.0, 3.5 * MM)  # the pad just past the edge: contact at its side
    tips = {}
    for push in (0.0, 1.0):
        sensor = TactipSim(world, noise_std=0.0, normal_push=push)
        press(sensor, world, pose)
        n = sensor.pin_count
        tips[push] = sensor.pin_tips(sensor.membrane_operator @ sensor.indentation(pose))
        touched = sensor.last_uplift > 0.2 * MM
    assert touched.any()
    radial = lambda t: np.hypot(t[touched, 0], t[touched, 1])  # noqa: E731
    assert np.all(radial(tips[1.0]) < radial(tips[0.0]))  # moved towards the axis
    assert np.all(tips[1.0][touched, 2] < tips[0.0][touched, 2])  # and lifted less
    assert n == 127


def test_the_drape_lifts_the_skin_past_the_edge(world: World, disk: Disk) -> None:
    """drape_length_mm > 0: pins just off the object (sensor x > 0 at r = 0) are lifted, the far free side is not."""
    pose = edge_pose(disk, 0.0, 0.0, 3.0 * MM)
    uplift = {}
    for length in (0.0, 2.0):
        sensor = TactipSim(world, noise_std=0.0, drape_length_mm=length)
        press(sensor, world, pose)
        uplift[length] = sensor.last_uplift
    x = sensor.lattice.base[:, 0]
    near = (x > 1 * MM) & (x < 5 * MM) & (np.abs(sensor.lattice.base[:, 1]) < 8 * MM)
    far = x > 15 * MM
    assert near.sum() >= 3 and np.all(uplift[2.0][near] > uplift[0.0][near] + 0.1 * MM)
    assert np.all(uplift[2.0] >= uplift[0.0] - 1e-9)
    assert np.all(uplift[2.0][far] < 0.01 * MM) and np.all(uplift[0.0][far] < 1e-3 * MM)  # 10 µm, 1 µm


# SHA-256 of the frames below as the sensor drew them before its contact geometry moved into
# touchlab.sensor.contact.PadContact: the refactor (and any later one) must leave them bit-identical.
PINNED_FRAMES_SHA256 = "7101c8b0a828a6bf082f14fa01df8ca8c4bf60940d1fc6bd2f51f78ac976783d"


def _pinned_frames(obj, edge_y: float, **keys) -> np.ndarray:
    """36 frames: presses at four (r, θ) with tilts, then short slides and twists, with every shear on."""
    with World(obj) as world:
        sensor = TactipSim(world, seed=3, press_shear_mm=0.19, edge_shear_mm=0.1, release_length_mm=0.5,
                           tilt_jitter_deg=1.0, **keys)
        sensor.reset(5)
        top, frames = obj.surface_z(), []
        for i, (r, th) in enumerate([(0, 0), (-4, 0.3), (5, -0.5), (2, 1.0)]):
            y = edge_y + r * MM
            for d in np.linspace(-1, 4, 6) * MM:
                world.set_sensor_pose(Pose(0.0, y, top - d, roll=0.05 * (i % 2), pitch=-0.04 * (i == 2),
                                           yaw=np.pi / 2 + th))
                frames.append(sensor.read())
            for k in range(3):
                world.set_sensor_pose(Pose(0.001 * k, y, top - 3 * MM, yaw=np.pi / 2 + th + 0.02 * k))
                frames.append(sensor.read())
    return np.stack(frames)


def test_frames_are_bit_identical_to_the_pinned_ones() -> None:
    """Pin images, depth images and a compliant object (the brick) hash to the frames pinned above."""
    import hashlib

    from touchlab.object.brick import Brick

    digest = hashlib.sha256()
    for obj, edge_y, keys in [(Disk(), 0.0525, {}), (Disk(), 0.0525, {"output": "depth"}), (Brick(), 0.0375, {})]:
        digest.update(_pinned_frames(obj, edge_y, **keys).tobytes())
    assert digest.hexdigest() == PINNED_FRAMES_SHA256
