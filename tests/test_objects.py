"""Objects: configs build, scenes compile and step cleanly, contours and height maps are right, bad input is caught."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import cv2
import mujoco
import numpy as np
import pytest
import shapely
from hydra.utils import get_class
from omegaconf import OmegaConf
from shapely.geometry import Polygon

import touchlab  # noqa: F401 - sets MUJOCO_GL before MuJoCo renders
from touchlab.config import CONF_DIR, compose
from touchlab.errors import TouchlabError
from touchlab.jobs.show import build_scene
from touchlab.object.disk import Disk
from touchlab.object.planar import PlanarObject
from touchlab.plugins import build_kind


def _is_planar(config: Path) -> bool:
    """Whether an object config builds a lamina (the 3-D surface objects have tests of their own)."""
    return issubclass(get_class(OmegaConf.load(config)["_target_"]), PlanarObject)


NAMES = sorted(p.stem for p in (CONF_DIR / "object").glob("*.yaml") if _is_planar(p))
_built: dict = {}


def build(name: str):
    if name not in _built:
        _built[name] = build_kind("object", compose("show", [f"object={name}"]).object)
    return _built[name]


def test_every_builtin_object_has_a_config():
    assert set(NAMES) >= {"disk", "teardrop", "clover", "volute", "spiral", "brick", "banana"}


@pytest.mark.parametrize("name", NAMES)
def test_scene_compiles_and_steps_without_warnings(name):
    obj = build(name)
    assert obj.name == name
    model = build_scene(obj).compile()
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{name}_geom") >= 0
    geom = model.geom(f"{name}_geom")
    assert geom.contype[0] == 0 and geom.conaffinity[0] == 0 and geom.group[0] == 1
    data = mujoco.MjData(model)
    for _ in range(round(1.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert [data.warning[i].number for i in range(len(data.warning))] == [0] * len(data.warning)
    # The mesh's top is at the object's surface height.
    mujoco.mj_forward(model, data)
    mesh = model.mesh(geom.dataid[0])
    local = model.mesh_vert[mesh.vertadr[0]: mesh.vertadr[0] + mesh.vertnum[0]]
    world = local @ data.geom_xmat[geom.id].reshape(3, 3).T + data.geom_xpos[geom.id]
    assert world[:, 2].min() == pytest.approx(0.0, abs=1e-6)
    assert world[:, 2].max() == pytest.approx(obj.surface_z(), abs=1e-6)
    assert np.allclose(world[:, :2].min(axis=0), obj.outline.bounds[:2], atol=1e-6)


def test_disk_contour_length():
    assert build("disk").contour.length == pytest.approx(np.pi * 0.105, rel=1e-3)


def _corner_or_end(contour, reach: float) -> np.ndarray:
    """Points within ``reach`` (arc length) of a sharp corner or an open end: where ±1 mm steps may cross the edge."""
    n = contour.normals
    turn = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", n, np.roll(n, -1, axis=0)), -1, 1)))
    corners = list(np.flatnonzero(turn > 5.0))
    if not contour.closed:
        corners += [0, len(n) - 1]
    near = np.zeros(len(n), bool)
    s = contour.arc_length
    for c in corners:
        d = np.abs(s - s[c])
        if contour.closed:
            d = np.minimum(d, contour.length - d)
        near |= d < reach
    return near


@pytest.mark.parametrize("name", NAMES)
def test_contour_frame_is_unit_orthogonal_and_outward(name):
    obj = build(name)
    c = obj.contour
    assert np.all(np.abs(np.linalg.norm(c.normals, axis=1) - 1) < 1e-6)
    assert np.all(np.abs(np.linalg.norm(c.tangents, axis=1) - 1) < 1e-6)
    assert np.all(np.abs(np.einsum("ij,ij->i", c.tangents, c.normals)) < 1e-6)
    assert c.closed == (name != "spiral")
    # On the outline within 0.1 mm.
    assert shapely.distance(shapely.points(c.points), obj.outline.exterior).max() < 1e-4
    # Outward: 1 mm out is off the object, 1 mm in is on it (except right at sharp corners and open ends).
    far = ~_corner_or_end(c, 2.5e-3)
    assert far.mean() > 0.94
    out = c.points + 1e-3 * c.normals
    inn = c.points - 1e-3 * c.normals
    assert not obj.contains(out[:, 0], out[:, 1]).any()
    assert obj.contains(inn[far, 0], inn[far, 1]).all()
    hm = obj.height_map()
    assert np.all(hm.sample(out[:, 0], out[:, 1]) < hm.sample(inn[far, 0], inn[far, 1]).min())


def test_spiral_contour_is_the_outer_side_of_the_ridge():
    obj = build("spiral")
    c = obj.contour
    # The ridge is 5 mm wide: 4 mm in along the normal is past the ridge, 2 mm in is on it.
    deep = c.points[10:-10] - 2.5e-3 * c.normals[10:-10]
    assert shapely.distance(shapely.points(deep), shapely.LineString(obj.centre_line)).max() < 1e-4
    assert c.length > 0.6


def test_disk_height_map():
    disk = build("disk")
    hm = disk.height_map(2e-4)
    assert hm.sample(np.array(0.0), np.array(0.0)) == pytest.approx(disk.height)
    assert hm.sample(np.array(0.0), np.array(0.0525 + 2e-3)) == 0.0
    assert hm.sample(np.array(0.0525 + 2e-3), np.array(0.0)) == 0.0
    ys = np.arange(0.048, 0.057, 5e-5)
    h = hm.sample(np.zeros_like(ys), ys)
    assert np.all(np.diff(h) <= 1e-12) and h[0] == pytest.approx(disk.height) and h[-1] == 0.0
    assert np.interp(0.5 * disk.height, h[::-1], ys[::-1]) == pytest.approx(0.0525, abs=5e-5)


def test_a_compliant_disk_rounds_its_edge_and_a_bad_compliance_is_refused():
    from touchlab.object.disk import Disk

    rigid, soft = Disk(), Disk(compliance=0.5)
    assert (rigid.compliance, soft.compliance) == (0.0, 0.5)
    ys = np.array([0.0525 - 1.5e-3])  # 1.5 mm inside the edge: the rigid top, the soft fillet's slope
    assert rigid.height_map().sample(np.zeros(1), ys)[0] == pytest.approx(rigid.height)
    assert soft.height_map().sample(np.zeros(1), ys)[0] < rigid.height - 2e-4
    with pytest.raises(TouchlabError, match="compliance=1.5 must be in"):
        Disk(compliance=1.5)


def test_compliant_brick_edge_is_rounded():
    brick = build("brick")
    assert brick.compliance > 0
    hm = brick.height_map()
    ys = np.array([0.0, 0.0375 - 0.5e-3, 0.0375 - 1.5e-3])
    h = hm.sample(np.zeros(3), ys)
    assert h[0] == pytest.approx(brick.height)
    assert h[1] < h[2] < h[0]


def test_banana_height_varies_around_its_mean():
    banana = build("banana")
    xs, ys = np.meshgrid(np.linspace(-0.1, 0.1, 201), np.linspace(-0.04, 0.04, 81))
    inside = banana.contains(xs, ys)
    top = banana.top_height(xs[inside], ys[inside])
    assert top.mean() == pytest.approx(banana.surface_z(), abs=2e-4)
    assert 2e-3 < top.max() - top.min() < 8e-3


def test_disk_height_map_is_fast():
    import time

    start = time.perf_counter()
    Disk().build_height_map(2e-4)
    assert time.perf_counter() - start < 1.0


def test_bad_inputs_raise_touchlab_errors():
    with pytest.raises(TouchlabError, match="-5"):
        Disk(diameter_mm=-5)
    bow_tie = Polygon([(0, 0), (0.02, 0.02), (0.02, 0), (0, 0.02)])
    with pytest.raises(TouchlabError, match=r"'bowtie' is self-intersecting near \(10, 10\) mm"):
        PlanarObject(bow_tie, 0.01, name="bowtie")
    with pytest.raises(TouchlabError, match="'nothing' is empty"):
        PlanarObject(Polygon(), 0.01, name="nothing")
    with pytest.raises(TouchlabError, match=r"radii_mm=\[30.0\]"):
        build_kind("object", {"_target_": "touchlab.object.volute.Volute", "radii_mm": [30.0]})
    with pytest.raises(TouchlabError, match="lobe_offset_mm=50"):
        build_kind("object", {"_target_": "touchlab.object.clover.Clover", "lobe_offset_mm": 50})


def test_show_object_writes_png(tmp_path):
    exe = Path(sys.executable).with_name("touchlab")
    env = {**os.environ, "TOUCHLAB_OUTPUTS": str(tmp_path)}
    result = subprocess.run([str(exe), "show", "object=clover"], env=env, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    png = tmp_path / "show" / "object_clover.png"
    assert str(png) in result.stdout
    image = cv2.imread(str(png))
    assert image is not None and image.shape[0] > 300 and image.shape[1] > 600
    # The render half is not blank: it has both the object's colour and the floor.
    right = image[:, image.shape[1] // 2:]
    assert right.std() > 10
