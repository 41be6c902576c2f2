"""A user's own object from a mesh file (STL, OBJ, PLY, ... anything ``trimesh`` reads): ``object=mesh
object.path=FILE``. The mesh's top is ray-cast straight down onto a grid, a height field whose bilinear
interpolation is the top and whose gradient gives the normals; the route is given in the config as plan
points (``route_mm``) or defaults to a line along x across the top (its longest stretch along y = 0).

The mesh is placed on the table: its lowest point at z = 0 and its footprint's bounding box centred on
the origin, after scaling by ``unit_mm`` (the size of one mesh unit in mm: 1 for a file in mm).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.ndimage import map_coordinates

from touchlab.errors import TouchlabError
from touchlab.object.solid import SolidSurface, check_number
from touchlab.object.surface import Route3D

#: Plan-view area (m²) below which a triangle is a wall seen edge-on and is left out of the ray cast.
EDGE_ON_AREA = 1e-14
#: Triangles ray-cast per batch (bounds the memory of the cell lists).
TRIANGLE_BATCH = 4096


class MeshObject(SolidSurface):
    """The top of the mesh in ``path`` as a height field at ``resolution_mm``, followed along its route."""

    rgba = (0.76, 0.8, 0.84, 1.0)

    def __init__(self, path: str | None = None, unit_mm: float = 1.0, resolution_mm: float = 0.5,
                 route_mm: list[list[float]] | None = None, route_margin_mm: float = 20.0,
                 compliance: float = 0.0, name: str = "mesh") -> None:
        if not path:
            raise TouchlabError(f"object {name!r}: set path=FILE, the mesh file to load (STL or OBJ), "
                                f"e.g. object=mesh object.path=/data/part.stl")
        self.path = Path(str(path)).expanduser()
        if not self.path.is_file():
            raise TouchlabError(f"object {name!r}: path={str(path)!r} is not a file; give the mesh file's path")
        scale = check_number(name, "unit_mm", unit_mm, 0.0, 1e6, low_open=True) * 1e-3
        self.resolution = check_number(name, "resolution_mm", resolution_mm, 0.05, 10.0) * 1e-3
        self.margin = check_number(name, "route_margin_mm", route_margin_mm, 0.0, 1e4) * 1e-3
        self.route_plan = None if route_mm is None else _plan_points(name, route_mm)
        vertices, faces = load_mesh(self.path, name)
        vertices = vertices * scale
        low, high = vertices.min(axis=0), vertices.max(axis=0)
        vertices = vertices - ((low[0] + high[0]) / 2, (low[1] + high[1]) / 2, low[2])
        self.heights, self.origin = top_height_field(vertices[faces], self.resolution)
        self.grad_y, self.grad_x = np.gradient(self.heights, self.resolution)
        super().__init__(name, compliance)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        rows, cols = self.heights.shape
        x0, y0 = self.origin
        return (x0, x0 + (cols - 1) * self.resolution, y0, y0 + (rows - 1) * self.resolution)

    def _cells(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, tuple[int, ...]]:
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        coords = np.stack([((y - self.origin[1]) / self.resolution).ravel(),
                           ((x - self.origin[0]) / self.resolution).ravel()])
        return coords, x.shape

    def surface_height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """The ray-cast heights interpolated bilinearly (0 off the grid)."""
        coords, shape = self._cells(x, y)
        return map_coordinates(self.heights, coords, order=1, mode="constant", cval=0.0).reshape(shape)

    def surface_normal(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(−∂f/∂x, −∂f/∂y, 1) normalised, from the height field's central-difference gradient."""
        coords, shape = self._cells(x, y)
        fx = map_coordinates(self.grad_x, coords, order=1, mode="constant", cval=0.0).reshape(shape)
        fy = map_coordinates(self.grad_y, coords, order=1, mode="constant", cval=0.0).reshape(shape)
        n = np.stack([-fx, -fy, np.ones_like(fx)], axis=-1)
        return n / np.linalg.norm(n, axis=-1, keepdims=True)

    def build_route(self) -> Route3D:
        if self.route_plan is not None:
            return self.polyline_route(self.route_plan)
        xs = np.arange(self.extent[0], self.extent[1], self.resolution)
        on_top = self.surface_height(xs, np.zeros_like(xs)) > 0
        if not on_top.any():
            raise TouchlabError(f"object {self.name!r}: the mesh has no top along y = 0 for the default route; "
                                "give route_mm: [[x, y], ...] (mm) over its top")
        first, last = longest_run(on_top)
        start, end = xs[first] + self.margin, xs[last] - self.margin
        if end - start < 2 * self.resolution:
            raise TouchlabError(f"object {self.name!r}: route_margin_mm={self.margin * 1e3:g} leaves no default "
                                f"route across a top {(xs[last] - xs[first]) * 1e3:.1f} mm long along y = 0; "
                                "lower it or give route_mm: [[x, y], ...] (mm) over the top")
        return self.line_route((start, 0.0), (end, 0.0))


def load_mesh(path: Path, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (n, 3) and triangles (m, 3) of the mesh file (several bodies are merged into one)."""
    import trimesh

    try:
        mesh = trimesh.load(str(path), force="mesh")
    except Exception as exc:  # noqa: BLE001 - whatever the reader raised, named with the file
        raise TouchlabError(f"object {name!r}: path={str(path)!r} could not be read as a mesh ({exc}); "
                            "give an STL, OBJ or PLY file") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise TouchlabError(f"object {name!r}: path={str(path)!r} holds no triangles; give a mesh file")
    return np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces, dtype=np.int64)


def top_height_field(triangles: np.ndarray, resolution: float) -> tuple[np.ndarray, tuple[float, float]]:
    """The highest point of the triangles (m, (t, 3, 3)) above each node of a grid ``resolution`` apart
    (a vertical ray cast from above), and the grid's origin; 0 where no triangle is above a node."""
    low, high = triangles[..., :2].min(axis=(0, 1)), triangles[..., :2].max(axis=(0, 1))
    origin = np.floor(low / resolution) * resolution - resolution
    cols, rows = (np.ceil((high - origin) / resolution).astype(int) + 2)
    heights = np.zeros(rows * cols)
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    area = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    keep = np.abs(area) > EDGE_ON_AREA
    for first in range(0, int(keep.sum()), TRIANGLE_BATCH):
        batch = triangles[keep][first: first + TRIANGLE_BATCH]
        _cast(batch, area[keep][first: first + TRIANGLE_BATCH], origin, resolution, cols, heights)
    return heights.reshape(rows, cols), (float(origin[0]), float(origin[1]))


def _cast(tri: np.ndarray, area: np.ndarray, origin: np.ndarray, resolution: float, cols: int,
          heights: np.ndarray) -> None:
    """Raise ``heights`` (flat, row-major grid) to each triangle's height at the nodes its plan covers."""
    lo = np.ceil((tri[..., :2].min(axis=1) - origin) / resolution - 1e-9).astype(int)
    hi = np.floor((tri[..., :2].max(axis=1) - origin) / resolution + 1e-9).astype(int)
    span = np.maximum(hi - lo + 1, 0)
    counts = span[:, 0] * span[:, 1]
    if counts.sum() == 0:
        return
    owner = np.repeat(np.arange(len(tri)), counts)
    k = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    i = lo[owner, 1] + k // span[owner, 0]
    j = lo[owner, 0] + k % span[owner, 0]
    px, py = origin[0] + j * resolution, origin[1] + i * resolution
    a, b, c = tri[owner, 0], tri[owner, 1], tri[owner, 2]
    w_a = ((b[:, 0] - px) * (c[:, 1] - py) - (b[:, 1] - py) * (c[:, 0] - px)) / area[owner]
    w_b = ((c[:, 0] - px) * (a[:, 1] - py) - (c[:, 1] - py) * (a[:, 0] - px)) / area[owner]
    w_c = 1.0 - w_a - w_b
    inside = (w_a >= -1e-9) & (w_b >= -1e-9) & (w_c >= -1e-9)
    z = w_a * a[:, 2] + w_b * b[:, 2] + w_c * c[:, 2]
    np.maximum.at(heights, (i * cols + j)[inside], z[inside])


def longest_run(mask: np.ndarray) -> tuple[int, int]:
    """First and last index of the longest run of True in ``mask`` (which holds at least one)."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    k = int(np.argmax(stops - starts))
    return int(starts[k]), int(stops[k])


def _plan_points(name: str, route_mm: object) -> np.ndarray:
    """``route_mm`` as (n, 2) metres, or a TouchlabError saying what it must be."""
    try:
        points = np.asarray(route_mm, dtype=float) * 1e-3
    except (TypeError, ValueError):
        points = np.zeros((0, 0))
    if points.ndim != 2 or points.shape[1] != 2 or len(points) < 2 or not np.all(np.isfinite(points)):
        raise TouchlabError(f"object {name!r}: route_mm={route_mm!r} must be a list of at least 2 [x, y] points "
                            "(mm, in the object frame: footprint centred on the origin)")
    if np.any(np.linalg.norm(np.diff(points, axis=0), axis=1) == 0):
        raise TouchlabError(f"object {name!r}: route_mm={route_mm!r} repeats a point; remove the repeat")
    if not math.isfinite(float(points.sum())):
        raise TouchlabError(f"object {name!r}: route_mm={route_mm!r} has a non-finite point")
    return points
