"""3-D surface objects: configs build, heights and normals match the analytic shapes, routes are on the
top with their directions ⟂ the normals, the MuJoCo geometry is the top, and bad keys name themselves."""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

import touchlab  # noqa: F401 - sets MUJOCO_GL before MuJoCo renders
from touchlab.config import compose
from touchlab.errors import TouchlabError
from touchlab.object.surface import SurfaceObject
from touchlab.plugins import build_kind
from touchlab.pose import Pose
from touchlab.world import World

SHAPES = ["dome", "incline"]
_built: dict[str, SurfaceObject] = {}


def build(name: str, **overrides: object) -> SurfaceObject:
    """The object ``name`` from its packaged config (cached when built with no overrides)."""
    if overrides:
        cfg = compose("show", [f"object={name}", *[f"object.{k}={v}" for k, v in overrides.items()]]).object
        return build_kind("object", cfg)
    if name not in _built:
        _built[name] = build_kind("object", compose("show", [f"object={name}"]).object)
    return _built[name]


def numeric_normal(obj: SurfaceObject, x: np.ndarray, y: np.ndarray, step: float = 1e-6) -> np.ndarray:
    """The unit normal (−∂f/∂x, −∂f/∂y, 1) of the top by central differences of ``surface_height``."""
    fx = (obj.surface_height(x + step, y) - obj.surface_height(x - step, y)) / (2 * step)
    fy = (obj.surface_height(x, y + step) - obj.surface_height(x, y - step)) / (2 * step)
    n = np.stack([-fx, -fy, np.ones_like(fx)], axis=-1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


@pytest.mark.parametrize("name", SHAPES)
def test_route_lies_on_the_top_with_directions_tangent(name):
    obj = build(name)
    assert isinstance(obj, SurfaceObject) and obj.name == name
    route = obj.route
    p, d, n = route.points, route.directions, route.normals
    assert np.allclose(p[:, 2], obj.surface_height(p[:, 0], p[:, 1]), atol=1e-12)
    assert np.allclose(n, obj.surface_normal(p[:, 0], p[:, 1]), atol=1e-12)
    assert np.allclose(np.linalg.norm(d, axis=1), 1) and np.allclose(np.linalg.norm(n, axis=1), 1)
    assert np.abs(np.einsum("ij,ij->i", d, n)).max() < 1e-9
    assert np.all(np.einsum("ij,ij->i", d[1:], p[1:] - p[:-1]) > 0)  # directions point along the route
    assert np.diff(route.arc_length).max() < 6e-4  # sampled every ~0.5 mm
    # The normals are the top's: they match the numerical gradient of surface_height.
    assert np.allclose(n[1:-1], numeric_normal(obj, p[1:-1, 0], p[1:-1, 1]), atol=1e-5)


def test_dome_normal_is_radial():
    dome = build("dome")
    centre = np.array([0.0, 0.0, 0.01 + 0.03 - 0.08])
    assert np.allclose(dome.centre, centre)
    rng = np.random.default_rng(0)
    radius, angle = 0.06 * np.sqrt(rng.uniform(size=200)), rng.uniform(0, 2 * np.pi, 200)  # inside the 62 mm rim
    x, y = radius * np.cos(angle), radius * np.sin(angle)
    z = dome.surface_height(x, y)
    points = np.column_stack([x, y, z])
    assert np.allclose(np.linalg.norm(points - centre, axis=1), 0.08)
    assert np.allclose(dome.surface_normal(x, y), (points - centre) / 0.08, atol=1e-12)
    route = dome.route
    tilt = np.degrees(np.arccos(route.normals[:, 2]))
    assert tilt[0] == pytest.approx(35.0) and tilt[-1] == pytest.approx(35.0) and tilt.min() < 0.2
    assert route.length == pytest.approx(0.08 * math.radians(70.0), rel=2e-3)  # the arc over the apex
    assert dome.height == pytest.approx(0.04, abs=1e-6) and dome.surface_z() == pytest.approx(route.points[0, 2])


def test_incline_normal_is_constant():
    incline = build("incline", slope_deg=30.0, height_mm=60.0)
    a = math.radians(30.0)
    x, y = np.meshgrid(np.linspace(-0.07, 0.07, 9), np.linspace(-0.04, 0.04, 5))
    assert np.allclose(incline.surface_normal(x, y), (-math.sin(a), 0.0, math.cos(a)))
    assert np.allclose(incline.surface_height(x, y), 0.06 + math.tan(a) * x)
    d = incline.route.directions
    assert np.allclose(d, (math.cos(a), 0.0, math.sin(a)))


@pytest.mark.parametrize("name", SHAPES)
def test_world_collides_with_and_renders_the_top(name):
    """The visual height field is the top the depth camera sees; the collision height field is there too."""
    obj = build(name)
    with World(obj) as world:
        geom = world.model.geom(f"{name}_geom")
        assert geom.type[0] == mujoco.mjtGeom.mjGEOM_HFIELD and geom.contype[0] == 0 and geom.group[0] == 1
        x, y, _ = obj.route.points[len(obj.route.points) // 3]
        world.set_sensor_pose(Pose(x=x, y=y, z=obj.height + 0.01))
        depth = world.render_depth(21, radius=0.01)
        cell = 2 * 0.01 / 21
        centres = (np.arange(21) + 0.5) * cell - 0.01
        gx, gy = np.meshgrid(x + centres, y - centres)
        assert np.abs(depth - obj.surface_height(gx, gy)).max() < 3e-4
    spec = mujoco.MjSpec()
    geoms = obj.add_collision_to_spec(spec, 3)
    assert len(geoms) == 1 and geoms[0].type == mujoco.mjtGeom.mjGEOM_HFIELD
    spec.compile()


@pytest.mark.parametrize("name, key, value, fix", [
    ("dome", "cap_height_mm", 90.0, "lower cap_height_mm"),
    ("dome", "sphere_radius_mm", "big", "must be a number"),
    ("dome", "route_tilt_deg", 60.0, "lower it or raise cap_height_mm"),
    ("incline", "slope_deg", 45.0, "raise height_mm"),
    ("incline", "width_mm", -1.0, "out of range"),
])
def test_bad_keys_are_named(name, key, value, fix):
    with pytest.raises(TouchlabError, match=key) as err:
        build(name, **{key: value})
    assert str(value) in str(err.value) and fix in str(err.value)
