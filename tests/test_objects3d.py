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
from touchlab.object.surface import Route3D, SurfaceObject
from touchlab.plugins import build_kind
from touchlab.pose import Pose
from touchlab.world import World

SHAPES = ["dome", "incline", "saddle", "cylinder", "wavy_ramp", "ring", "turning_prism"]
EDGES = ["ring", "turning_prism"]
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
    # The normals are the top's: they match the numerical gradient of surface_height (for an edge, just inside it).
    assert route.closed == (name == "ring") and (route.edge_normals is not None) == (name in EDGES)
    inner = p if route.edge_normals is None else p - 1e-3 * route.edge_normals
    assert np.allclose(obj.surface_normal(inner[:, 0], inner[:, 1]), numeric_normal(obj, inner[:, 0], inner[:, 1]),
                       atol=1e-5)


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
        wall = obj.footprint_distance(gx, gy)
        away = np.ones(gx.shape, bool) if wall is None else np.abs(wall) > 1e-3  # off the one-cell walls
        assert away.mean() > 0.5
        assert np.abs(depth - obj.surface_height(gx, gy))[away].max() < 3e-4
    spec = mujoco.MjSpec()
    geoms = obj.add_collision_to_spec(spec, 3)
    assert len(geoms) == 1 and geoms[0].type == mujoco.mjtGeom.mjGEOM_HFIELD
    spec.compile()


def test_saddle_cylinder_and_wavy_ramp_normals_are_analytic():
    rng = np.random.default_rng(1)
    x, y = rng.uniform(-0.035, 0.035, (2, 100))
    saddle = build("saddle")
    n = np.column_stack([-x / 0.12, y / 0.12, np.ones_like(x)])
    assert np.allclose(saddle.surface_normal(x, y), n / np.linalg.norm(n, axis=1, keepdims=True))
    assert np.allclose(saddle.surface_height(x, y), 0.04 + (x**2 - y**2) / 0.24)
    cylinder = build("cylinder")
    z = cylinder.surface_height(x, y)
    assert np.allclose(np.hypot(y, z - 0.04), 0.04)  # on the side, 40 mm from the axis at (y, z) = (0, 40 mm)
    assert np.allclose(cylinder.surface_normal(x, y), np.column_stack([0 * x, y, z - 0.04]) / 0.04)
    tilt = np.degrees(np.arccos(cylinder.route.normals[[0, -1], 2]))
    assert np.allclose(tilt, 50.0)
    ramp = build("wavy_ramp")
    k = 2 * np.pi / 0.05
    grad = math.tan(math.radians(8.0)) + 0.003 * k * np.cos(k * x)
    n = np.column_stack([-grad, 0 * x, np.ones_like(x)])
    assert np.allclose(ramp.surface_normal(x, y), n / np.linalg.norm(n, axis=1, keepdims=True))


def test_ring_rim_is_a_closed_edge_with_radial_edge_normals():
    ring = build("ring")
    route = ring.route
    p, d, n, e = route.points, route.directions, route.normals, route.edge_normals
    assert ring.follow_kind == "edge" and route.closed
    assert np.allclose(np.hypot(p[:, 0], p[:, 1]), 0.045) and np.allclose(p[:, 2], 0.06)
    assert np.allclose(p[0], (0.0, 0.045, 0.06))  # 12 o'clock, then counter-clockwise
    assert np.allclose(n, (0.0, 0.0, 1.0))
    assert np.allclose(e, np.column_stack([p[:, :2] / 0.045, np.zeros(len(p))]))
    assert np.allclose(d, np.column_stack([-p[:, 1], p[:, 0], np.zeros(len(p))]) / 0.045, atol=1e-4)
    assert route.length == pytest.approx(2 * np.pi * 0.045, rel=1e-4)
    hm = ring.height_map()
    out, inn = p + 1e-3 * e, p - 1e-3 * e  # 1 mm off the edge is the table, 1 mm in is the rim
    assert np.all(hm.sample(out[:, 0], out[:, 1]) == 0) and np.allclose(hm.sample(inn[:, 0], inn[:, 1]), 0.06)


def test_turning_prism_edge_climbs_and_turns_analytically():
    prism = build("turning_prism")
    route = prism.route
    p, d, n, e = route.points, route.directions, route.normals, route.edge_normals
    c = 0.02 / math.radians(120.0)  # climb per radian
    u, v = p[:, 0] - prism.axis[0], p[:, 1] - prism.axis[1]
    phi, radius = np.arctan2(v, u), np.hypot(u, v)
    assert np.allclose(radius, 0.09) and np.allclose(p[:, 2], 0.015 + c * (phi + math.radians(60.0)))
    assert p[-1, 2] - p[0, 2] == pytest.approx(0.02 * (1 - 2 * 0.02 / 0.09 / math.radians(120.0)))
    want_d = np.column_stack([-0.09 * np.sin(phi), 0.09 * np.cos(phi), np.full(len(p), c)])
    want_n = np.column_stack([c * np.sin(phi) / 0.09, -c * np.cos(phi) / 0.09, np.ones(len(p))])
    assert np.allclose(d, want_d / np.linalg.norm(want_d, axis=1, keepdims=True), atol=1e-6)
    assert np.allclose(n, want_n / np.linalg.norm(want_n, axis=1, keepdims=True))
    assert np.allclose(e, np.column_stack([np.cos(phi), np.sin(phi), np.zeros(len(p))]))
    for a, b in [(d, n), (d, e), (n, e)]:  # direction, normal and edge normal are mutually ⟂
        assert np.abs(np.einsum("ij,ij->i", a, b)).max() < 1e-6
    hm = prism.height_map()
    out, inn = p + 1e-3 * e, p - 1e-3 * e
    assert np.all(hm.sample(out[:, 0], out[:, 1]) == 0) and np.all(hm.sample(inn[:, 0], inn[:, 1]) > 0.0149)


def _mesh_file(tmp_path, mesh, name: str) -> str:
    path = tmp_path / name
    mesh.export(str(path))
    return str(path)


def test_mesh_file_box_gives_its_top_and_a_default_route(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    path = _mesh_file(tmp_path, trimesh.creation.box(extents=(60.0, 40.0, 15.0)), "box.stl")
    obj = build_kind("object", compose("show", ["object=mesh", f"object.path={path}"]).object)
    assert obj.follow_kind == "surface" and obj.height == pytest.approx(0.015)
    x, y = np.meshgrid(np.linspace(-0.029, 0.029, 7), np.linspace(-0.019, 0.019, 5))
    assert np.allclose(obj.surface_height(x, y), 0.015) and np.allclose(obj.surface_normal(x, y), (0, 0, 1))
    assert obj.surface_height(np.array([0.032, 0.0]), np.array([0.0, 0.022])).max() == 0.0
    route = obj.route  # along x across the top, 20 mm in from its ends
    assert route.points[0, 0] == pytest.approx(-0.01, abs=6e-4) and route.points[-1, 0] == pytest.approx(0.01, abs=6e-4)
    assert np.allclose(route.points[:, 1:], (0.0, 0.015)) and np.allclose(route.directions, (1, 0, 0))
    with World(obj) as world:
        world.set_sensor_pose(Pose(z=0.03))
        assert world.render_depth(9, radius=0.01) == pytest.approx(0.015, abs=2e-4)


def test_mesh_file_sphere_heights_and_normals_and_given_route(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    path = _mesh_file(tmp_path, trimesh.creation.icosphere(subdivisions=5, radius=30.0), "ball.obj")
    obj = build_kind("object", compose("show", ["object=mesh", f"object.path={path}",
                                                "object.route_mm=[[-20,-10],[0,0],[20,-10]]"]).object)
    rng = np.random.default_rng(2)
    radius, angle = 0.025 * np.sqrt(rng.uniform(size=100)), rng.uniform(0, 2 * np.pi, 100)
    x, y = radius * np.cos(angle), radius * np.sin(angle)
    z = obj.surface_height(x, y)
    centre = np.array([0.0, 0.0, 0.03])
    assert np.abs(z - (0.03 + np.sqrt(0.03**2 - x**2 - y**2))).max() < 1e-4  # the facets sag < 0.1 mm
    exact = (np.column_stack([x, y, z]) - centre) / 0.03
    angle_error = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", obj.surface_normal(x, y), exact), -1, 1)))
    assert angle_error.max() < 2.0  # the facets of a 5-times divided icosahedron span ~2°
    route = obj.route
    assert np.allclose(route.points[[0, -1], :2], [(-0.02, -0.01), (0.02, -0.01)])
    assert np.abs(route.points[:, 1] + 0.01 - 0.5 * (0.02 - np.abs(route.points[:, 0]))).max() < 1e-9
    assert np.abs(np.einsum("ij,ij->i", route.directions, route.normals)).max() < 1e-9


def test_mesh_default_route_keeps_to_the_longest_stretch_of_top(tmp_path):
    """Two blocks with a gap: the default line along x stays on the longer one, never over the table."""
    trimesh = pytest.importorskip("trimesh")
    long_block = trimesh.creation.box(extents=(60.0, 40.0, 10.0))
    long_block.apply_translation((-20.0, 0.0, 5.0))  # x from −50 to 10 mm
    short_block = trimesh.creation.box(extents=(20.0, 40.0, 10.0))
    short_block.apply_translation((40.0, 0.0, 5.0))  # x from 30 to 50 mm
    path = _mesh_file(tmp_path, trimesh.util.concatenate([long_block, short_block]), "blocks.stl")
    obj = build_kind("object", compose("show", ["object=mesh", f"object.path={path}",
                                                "object.route_margin_mm=5"]).object)
    x = obj.route.points[:, 0]
    assert np.allclose(obj.route.points[:, 2], 0.01)
    assert x.min() == pytest.approx(-0.045, abs=6e-4) and x.max() == pytest.approx(0.005, abs=6e-4)
    hole = build_kind("object", compose("show", ["object=mesh", f"object.path={path}",
                                                 "object.route_margin_mm=30"]).object)
    with pytest.raises(TouchlabError, match="route_margin_mm=30 leaves no default route"):
        hole.route


@pytest.mark.parametrize("overrides, match", [
    ([], "set path=FILE"),
    (["object.path=/no/such/file.stl"], "path='/no/such/file.stl' is not a file"),
    (["object.path=PATH", "object.route_mm=[[0,0]]"], "route_mm=.*at least 2"),
    (["object.path=PATH", "object.unit_mm=0"], "unit_mm=0"),
])
def test_mesh_keys_are_checked(tmp_path, overrides, match):
    trimesh = pytest.importorskip("trimesh")
    path = _mesh_file(tmp_path, trimesh.creation.box(extents=(60.0, 40.0, 15.0)), "box.stl")
    cfg = compose("show", ["object=mesh", *[o.replace("PATH", path) for o in overrides]]).object
    with pytest.raises(TouchlabError, match=match):
        build_kind("object", cfg)


@pytest.mark.parametrize("name, key, value, fix", [
    ("dome", "cap_height_mm", 90.0, "lower cap_height_mm"),
    ("dome", "sphere_radius_mm", "big", "must be a number"),
    ("dome", "route_tilt_deg", 60.0, "lower it or raise cap_height_mm"),
    ("incline", "slope_deg", 45.0, "raise height_mm"),
    ("incline", "width_mm", -1.0, "out of range"),
    ("saddle", "curvature_radius_mm", 20.0, "raise height_mm"),
    ("cylinder", "route_tilt_deg", 85.0, "out of range"),
    ("wavy_ramp", "amplitude_mm", 40.0, "raise height_mm"),
    ("ring", "wall_mm", 50.0, "keep it below half"),
    ("turning_prism", "outer_radius_mm", 30.0, "must exceed inner_radius_mm"),
])
def test_bad_keys_are_named(name, key, value, fix):
    with pytest.raises(TouchlabError, match=key) as err:
        build(name, **{key: value})
    assert str(value) in str(err.value) and fix in str(err.value)


class _Tilted(SurfaceObject):
    """A top covering its whole raster (no table in it): z = 20 mm + 0.2·x over ±30 mm."""

    name = "tilted"

    @property
    def extent(self):
        return (-0.03, 0.03, -0.03, 0.03)

    def surface_height(self, x, y):
        return 0.02 + 0.2 * np.asarray(x, dtype=float) + 0 * np.asarray(y, dtype=float)

    def surface_normal(self, x, y):
        shape = np.broadcast(np.asarray(x), np.asarray(y)).shape
        return np.broadcast_to(np.array([-0.2, 0.0, 1.0]) / math.hypot(0.2, 1.0), (*shape, 3)).copy()

    def build_route(self):
        return Route3D.from_points(np.array([[-0.01, 0, 0.018], [0.01, 0, 0.022]]), self.surface_normal([0, 0], [0, 0]))

    def add_to_spec(self, spec):
        pass


@pytest.mark.parametrize("name", ["dome", "tilted"])
def test_collision_height_field_is_at_the_tops_height(name):
    """MuJoCo rescales height-field data to [0, 1]: the collision field must still put the top at its height,
    also for a top whose raster holds no table (its lowest cell well above z = 0)."""
    obj = _Tilted() if name == "tilted" else build(name)
    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.01])
    obj.add_collision_to_spec(spec, 3)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    group = np.array([0, 0, 0, 1, 0, 0], dtype=np.uint8)
    for x, y in [(-0.02, 0.01), (0.0, 0.0), (0.015, -0.02)]:
        geom = np.zeros(1, dtype=np.int32)
        distance = mujoco.mj_ray(model, data, np.array([x, y, 0.5]), np.array([0.0, 0.0, -1.0]), group, 1, -1, geom)
        assert 0.5 - distance == pytest.approx(float(obj.surface_height(x, y)), abs=2e-5)
