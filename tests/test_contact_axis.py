"""Sensor images against 3-D geometry: the pad's penetration measured along the sensor's own axis.

A pad held normal to a tilted flat or to a dome's side at a local depth sees what a level pad sees at that
depth (on a flat, or at the dome's apex), in its indentation, its pin positions and its image; the laminae
keep the small-angle plane model their pinned frames were made with.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import touchlab  # noqa: F401 - sets MUJOCO_GL before MuJoCo renders
from touchlab.object.dome import Dome
from touchlab.object.flat import Flat
from touchlab.object.incline import Incline
from touchlab.pose import Pose
from touchlab.sensor.contact import PadContact, quaternion_matrix
from touchlab.sensor.tactip_sim import TactipSim
from touchlab.world import World

MM = 1e-3
#: Agreement asked of two frames at the same local geometry: pin positions (px), grey levels (mean |Δ|, max |Δ|).
PIN_TOLERANCE_PX = 0.01
IMAGE_MEAN_TOLERANCE = 0.05
IMAGE_MAX_TOLERANCE = 6


def normal_pose(point: np.ndarray, normal: np.ndarray, depth: float, yaw: float = 0.0) -> Pose:
    """The pose whose z axis is ``normal`` with the pad tip ``depth`` inside the surface at ``point``, turned by
    ``yaw`` about that axis (R = R_tilt · Rz(yaw), written as the Pose's extrinsic roll, pitch, yaw)."""
    nx, ny, nz = normal
    tilt = quaternion_matrix(Pose(roll=math.atan2(-ny, math.hypot(nx, nz)), pitch=math.atan2(nx, nz)).quaternion())
    c, s = math.cos(yaw), math.sin(yaw)
    rotation = tilt @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    tip = np.asarray(point, dtype=float) - depth * np.asarray(normal, dtype=float)
    return Pose(*tip, roll=math.atan2(rotation[2, 1], rotation[2, 2]), pitch=-math.asin(rotation[2, 0]),
                yaw=math.atan2(rotation[1, 0], rotation[0, 0]))


def frame(world: World, sensor: TactipSim, pose: Pose) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(image, pin positions, indentation) of one fresh frame at ``pose``."""
    world.set_sensor_pose(pose)
    sensor.reset(0)
    image = sensor.read()
    return image.astype(int), sensor.last_pins.copy(), sensor.indentation(pose)


def assert_same_frame(a: tuple, b: tuple) -> None:
    (image_a, pins_a, h_a), (image_b, pins_b, h_b) = a, b
    assert h_a.max() > 0.5 * MM
    assert np.abs(h_a - h_b).max() < 1e-6
    assert np.abs(pins_a - pins_b).max() < PIN_TOLERANCE_PX
    assert np.abs(image_a - image_b).mean() < IMAGE_MEAN_TOLERANCE
    assert np.abs(image_a - image_b).max() <= IMAGE_MAX_TOLERANCE


@pytest.fixture(scope="module")
def level_flat():
    """Level frames on the flat (the planar path) at 1 and 3 mm."""
    flat = Flat()
    with World(flat) as world:
        sensor = TactipSim(world, noise_std=0.0)
        yield {depth: frame(world, sensor, Pose(z=flat.surface_z() - depth)) for depth in (1 * MM, 3 * MM)}


@pytest.mark.parametrize("depth", [1 * MM, 3 * MM])
@pytest.mark.parametrize("slope_deg, yaw", [(-30.0, 0.0), (30.0, 0.9), (15.0, -2.0)])
def test_a_pad_normal_to_a_tilted_flat_sees_the_level_flat_image(level_flat, depth, slope_deg, yaw):
    incline = Incline(slope_deg=slope_deg, height_mm=60.0)
    with World(incline) as world:
        sensor = TactipSim(world, noise_std=0.0)
        centre = np.array([0.0, 0.0, float(incline.surface_height(0.0, 0.0))])
        pose = normal_pose(centre, incline.unit_normal, depth, yaw)
        axis = quaternion_matrix(pose.quaternion())[:, 2]
        assert np.allclose(axis, incline.unit_normal) and math.degrees(math.acos(axis[2])) == pytest.approx(abs(slope_deg))
        tilted = frame(world, sensor, pose)
    level = level_flat[depth]
    if yaw:  # the flat is round and level: its frame does not depend on yaw
        with World(Flat()) as world:
            level = frame(world, TactipSim(world, noise_std=0.0), Pose(z=Flat().surface_z() - depth, yaw=yaw))
    assert_same_frame(tilted, level)


@pytest.mark.parametrize("height_source", ["raster", "depth_camera"])
def test_a_pad_normal_to_the_domes_side_sees_the_apex_image(height_source):
    """The dome is a sphere: a pad at 30° (and 20°) normal to its side at a depth is the pad at its apex."""
    dome = Dome()
    with World(dome) as world:
        sensor = TactipSim(world, noise_std=0.0, height_source=height_source)
        for depth, yaw in [(1 * MM, 0.0), (3 * MM, 0.7)]:
            apex = frame(world, sensor, Pose(z=dome.height - depth, yaw=yaw))
            for tilt_deg, azimuth in [(30.0, 2.0), (20.0, -1.0)]:
                t = math.radians(tilt_deg)
                normal = np.array([math.sin(t) * math.cos(azimuth), math.sin(t) * math.sin(azimuth), math.cos(t)])
                side = frame(world, sensor, normal_pose(dome.centre + dome.radius * normal, normal, depth, yaw))
                if height_source == "raster":
                    assert_same_frame(side, apex)
                else:  # the depth camera renders the visual height field, 0.5 mm cells: a few µm off
                    assert np.abs(side[2] - apex[2]).max() < 10e-6 and np.abs(side[1] - apex[1]).max() < 0.02


def test_the_dome_presses_less_of_the_pad_than_the_flat_at_the_same_depth(level_flat):
    """The curvature is seen: at the same local depth the 80 mm sphere indents a smaller patch than the flat."""
    dome = Dome()
    with World(dome) as world:
        sensor = TactipSim(world, noise_std=0.0)
        image, pins, h = frame(world, sensor, Pose(z=dome.height - 3 * MM))
        rest = sensor.reference_pins
    _, flat_pins, flat_h = level_flat[3 * MM]
    assert h.max() == pytest.approx(flat_h.max(), abs=2e-6)  # the same depth at the tip
    assert 0.5 * flat_h.sum() < h.sum() < 0.95 * flat_h.sum()
    assert np.linalg.norm(pins - rest, axis=1).mean() < np.linalg.norm(flat_pins - rest, axis=1).mean()


def test_the_axis_model_is_exact_on_a_flat_and_the_plane_model_is_kept_for_laminae():
    flat = Flat()
    with World(flat) as world:
        plane = PadContact(world, 0.02, 0.75 * MM)
        axis = PadContact(world, 0.02, 0.75 * MM, tilt_model="axis")
        assert not plane.along_axis and axis.along_axis
        pose = Pose(0.003, -0.002, flat.surface_z() - 2 * MM, roll=math.radians(20), pitch=math.radians(-10), yaw=0.3)
        level = pose.moved(roll=0.0, pitch=0.0)
        np.testing.assert_array_equal(axis.indentation(level), plane.indentation(level))  # level: one path
        np.testing.assert_allclose(axis.axis_indentation(level), plane.indentation(level), atol=1e-7)
        # On the flat top z = H the ray from a pad point q along the axis a meets it at s = (H − q_z) / a_z.
        rotation = quaternion_matrix(pose.quaternion())
        q = np.array([pose.x, pose.y, pose.z]) + (rotation @ np.vstack([axis.sample_x, axis.sample_y,
                                                                         axis.pad_surface])).T
        exact = np.maximum((flat.surface_z() - q[:, 2]) / rotation[2, 2], 0.0)
        h = axis.indentation(pose)
        np.testing.assert_allclose(h, exact, atol=1e-7)
        small_angle = plane.indentation(pose)
        assert 0.02 * MM < np.abs(small_angle - h).max() < 0.5 * MM  # the plane model's error at 22° of tilt
    with World(Dome()) as world:
        assert PadContact(world, 0.02, 0.75 * MM).along_axis and not PadContact(world, 0.02, 0.75 * MM,
                                                                                  tilt_model="plane").along_axis


def test_gelsight_sees_the_domes_side_as_its_apex():
    """The GelSight-style plugin shares PadContact, so it gets the penetration along its axis too."""
    gelsight = pytest.importorskip("touchlab_gelsight.sensor")
    dome = Dome()
    with World(dome) as world:
        sensor = gelsight.GelSightSim(world, noise_std=0.0)
        world.set_sensor_pose(Pose(z=dome.height - 1.5 * MM, yaw=0.4))
        apex = sensor.read().astype(int)
        normal = np.array([math.sin(0.5), 0.0, math.cos(0.5)])
        world.set_sensor_pose(normal_pose(dome.centre + dome.radius * normal, normal, 1.5 * MM, 0.4))
        side = sensor.read().astype(int)
    assert np.abs(apex - sensor.reference_image().astype(int)).mean() > 1.0  # the press shows
    assert np.abs(side - apex).mean() < IMAGE_MEAN_TOLERANCE and np.abs(side - apex).max() <= IMAGE_MAX_TOLERANCE


@pytest.mark.parametrize("tilt_deg, offset_mm", [(15.0, -5.0), (30.0, 0.0)])
def test_at_a_rims_edge_the_axis_sees_where_each_ray_last_leaves_the_object(tilt_deg, offset_mm):
    """Against a brute-force march up every ray (10 µm steps): the penetration is where the ray last leaves
    the rim, also for rays that enter its wall from the side above the pad's surface."""
    from touchlab.object.ring import Ring

    ring = Ring()
    with World(ring) as world:
        contact = PadContact(world, 0.02, 0.75 * MM)
        route = ring.route
        point, normal, out = route.points[100], route.normals[100], route.edge_normals[100]
        t = math.radians(tilt_deg)
        axis = math.cos(t) * normal + math.sin(t) * out  # tilted off the rim, towards its outside
        pose = normal_pose(point + offset_mm * MM * out, axis, 2 * MM)
        h = contact.indentation(pose)
        rotation = quaternion_matrix(pose.quaternion())
        start = np.array([pose.x, pose.y, pose.z]) + (rotation @ np.vstack([contact.sample_x, contact.sample_y,
                                                                             contact.pad_surface])).T
        steps = np.arange(0.0, 0.02, 1e-5)
        rays = start[:, None, :] + steps[None, :, None] * rotation[:, 2]
        inside = rays[..., 2] < ring.height_map(0.2 * MM).sample(rays[..., 0], rays[..., 1])
        last = np.where(inside.any(axis=1), steps[len(steps) - 1 - np.argmax(inside[:, ::-1], axis=1)], 0.0)
    assert (last > 0).sum() > 50 and h.max() > 1.5 * MM
    assert np.abs(h - last).max() < 2e-5


def test_a_tilt_jitter_on_the_depth_camera_path_leaves_the_world_pose_alone():
    dome = Dome()
    with World(dome) as world:
        sensor = TactipSim(world, noise_std=0.0, height_source="depth_camera", tilt_jitter_deg=2.0)
        sensor.reset(3)
        assert sensor.tilt != (0.0, 0.0)
        pose = Pose(0.01, 0.0, dome.height - 2 * MM, roll=0.1, yaw=0.2)
        world.set_sensor_pose(pose)
        h = sensor.indentation(pose)
        assert world.sensor_pose == pose and h.max() > 1 * MM
