"""The contact geometry any simulated optical tactile sensor starts from: how far the object presses
into a rounded pad at the sensor's pose.

A :class:`PadContact` samples the object's top surface on a square grid over the pad's circular
footprint (in the sensor frame: origin at the pad tip, x along the sensor's yaw, grid row 0 at
sensor +y), from the object's height raster or from the world's orthographic depth camera, and
returns the penetration of the pad's surface (a spherical cap, tilted by the pose's roll and
pitch) at each sample, reduced by the object's compliance. Sensors turn that indentation into
pins (``tactip_sim``) or shaded gel images (the GelSight plugin).

A tilted pad is pressed into the object in one of two ways (``tilt_model``). ``"plane"`` (the
paper's laminae, whose tilts are small): the tilt adds a plane to the pad's surface over the
vertical heights under it (small-angle). ``"axis"`` (any 6-DoF pose against a curved 3-D top): the
penetration is measured along the sensor's own axis, by casting a ray from each sample up the axis
against the top's heights, so a pad held normal to a dome's side at a depth sees what a level pad
sees on a flat at that depth. ``"auto"`` picks ``"axis"`` for a 3-D surface object
(:class:`~touchlab.object.surface.SurfaceObject`) and ``"plane"`` for the others; a level pad
(roll = pitch = 0) gives the same indentation either way.
"""
from __future__ import annotations

import numpy as np

from touchlab.errors import TouchlabError
from touchlab.heightmap import HeightMap
from touchlab.object.surface import SurfaceObject
from touchlab.pose import Pose
from touchlab.world import World

RASTER_RESOLUTION = 0.2e-3  # cell size (m) of the object's height raster sampled on the raster path
HEIGHT_SOURCES = ("raster", "depth_camera")
MAX_COMPLIANCE = 0.9  # an object's compliance is capped here: it always indents the pad somewhat
TILT_MODELS = ("auto", "plane", "axis")
AXIS_TOLERANCE = 1e-7  # metres: the ray cast along the axis stops when every sample is this close to the top
#: Half-width of the level depth render a tilted pad's rays are cast against, in pad radii: the rays from a
#: pad tilted 40° and pressed 6 mm leave its footprint by up to 0.85 of its radius.
AXIS_RENDER_SCALE = 2.0
AXIS_MARCH_STEP = 0.8e-3  # metres: the ray is marched in steps this long before the step holding its exit is refined
#: The deepest penetration along the axis looked for, in pad radii: a ray still inside the object this far
#: up from the pad's surface reads this depth (far past the 6 mm a pad is pressed).
AXIS_REACH = 0.5
AXIS_ITERATIONS = 16  # at most this many bracketed secant steps after the first (a dome takes one)


class PadContact:
    """Indentation of a pad of footprint radius ``pad_radius`` (m) by the world's object.

    ``surface_radius`` (m) is the radius of curvature of the pad's surface: the default (the
    footprint radius) is a hemisphere like the TacTip's; a larger one is a flatter gel whose rim
    sits ``sag`` above its tip. ``sample_spacing`` (m) is the grid's cell size before it is rounded
    to a whole number of cells across the pad.
    """

    def __init__(self, world: World, pad_radius: float, sample_spacing: float, height_source: str = "raster",
                 surface_radius: float | None = None, tilt_model: str = "auto") -> None:
        if height_source not in HEIGHT_SOURCES:
            raise TouchlabError(f"sensor key height_source={height_source!r} is not valid; "
                                f"choose one of: {', '.join(HEIGHT_SOURCES)}")
        if tilt_model not in TILT_MODELS:
            raise TouchlabError(f"tilt_model={tilt_model!r} is not valid; choose one of: {', '.join(TILT_MODELS)}")
        #: Whether a tilted pad's penetration is measured along the sensor's axis (else: the small-angle plane).
        self.along_axis = tilt_model == "axis" or (tilt_model == "auto" and isinstance(world.obj, SurfaceObject))
        curvature = pad_radius if surface_radius is None else float(surface_radius)
        if curvature < pad_radius:
            raise TouchlabError(f"the pad's surface radius ({curvature * 1e3:g} mm) must be at least its footprint "
                                f"radius ({pad_radius * 1e3:g} mm)")
        self.world = world
        self.pad_radius = pad_radius
        self.height_source = height_source
        self.compliance = float(np.clip(world.obj.compliance, 0.0, MAX_COMPLIANCE))
        # Pixel centres of an n × n square over the pad (row 0 = sensor +y), the grid the depth
        # camera renders, keeping the samples inside the pad's footprint.
        self.grid_size = int(np.ceil(2 * pad_radius / sample_spacing))
        self.cell = 2 * pad_radius / self.grid_size
        centres = (np.arange(self.grid_size) + 0.5) * self.cell - pad_radius
        gx, gy = np.meshgrid(centres, -centres)
        self.inside = np.hypot(gx, gy) < pad_radius * 0.999
        self.sample_x = gx[self.inside]
        self.sample_y = gy[self.inside]
        rho2 = self.sample_x**2 + self.sample_y**2
        self.pad_surface = (curvature - np.sqrt(curvature**2 - rho2)).astype(np.float32)
        self.indent_scale = 1.0 - self.compliance  # compliant objects: less effective indentation
        self.sample_reach = float(np.sqrt(rho2).max())
        raster = world.obj.height_map(RASTER_RESOLUTION)
        self._height_map = raster if height_source == "raster" else None
        self.top = float(raster.heights.max())
        self._heights_key: tuple[float, float, float] | None = None
        self._heights = np.zeros(0, dtype=np.float32)
        self._local_key: tuple[float, float, float, float] | None = None
        self._local: HeightMap | None = None

    def __len__(self) -> int:
        """Samples under the pad."""
        return len(self.sample_x)

    def spread(self, sigma: float) -> float:
        """A smoothing length ``sigma`` (m) widened by the object's compliance (soft objects round the edge)."""
        return sigma * (1.0 + 2.0 * self.compliance)

    def object_heights(self, pose: Pose) -> np.ndarray:
        """Object top-surface height (m above the table) at the samples under the pad."""
        if self._height_map is None:
            if self.world.sensor_pose != pose:
                self.world.set_sensor_pose(pose)
            return self.world.render_depth(self.grid_size, level=True, radius=self.pad_radius)[self.inside]  # tilt: in indentation
        key = (pose.x, pose.y, pose.yaw)
        if key != self._heights_key:  # a tap's frames share x, y and yaw: sample the raster once
            c, s = np.cos(pose.yaw), np.sin(pose.yaw)
            x = pose.x + c * self.sample_x - s * self.sample_y
            y = pose.y + s * self.sample_x + c * self.sample_y
            self._heights, self._heights_key = self._height_map.sample(x, y), key
        return self._heights.copy()

    def indentation(self, pose: Pose, roll: float | None = None, pitch: float | None = None) -> np.ndarray:
        """Penetration h (m, float32) of the object into the pad at each sample, compliance included.

        ``roll``/``pitch`` (rad; default the pose's) tilt the pad: with ``along_axis`` the penetration is
        measured along the tilted sensor's axis (:meth:`axis_indentation`); otherwise they add a plane to
        its surface, so the pad pressed onto a flat surface goes deeper on its lower side (small-angle model).
        """
        roll = pose.roll if roll is None else roll
        pitch = pose.pitch if pitch is None else pitch
        if self.along_axis and (roll or pitch):
            return self.axis_indentation(pose.moved(roll=float(roll), pitch=float(pitch)))
        if pose.z - (abs(roll) + abs(pitch)) * self.sample_reach > self.top:
            return np.zeros(len(self.pad_surface), dtype=np.float32)  # above the highest point: no contact
        pad = self.pad_surface + np.float32(pose.z)
        if roll or pitch:
            pad = pad + (roll * self.sample_y - pitch * self.sample_x).astype(np.float32)
        h = self.object_heights(pose) - pad
        np.maximum(h, 0.0, out=h)
        if self.indent_scale != 1.0:
            h *= np.float32(self.indent_scale)
        return h

    def axis_indentation(self, pose: Pose) -> np.ndarray:
        """Penetration (m, float32) along the sensor's axis at each sample, the pad at the 6-DoF ``pose``.

        Each sample's ray runs from its point on the pad's surface up the sensor's z axis; the penetration
        is the distance s at which it last leaves the object (where its height meets the top's height
        under it, as a depth camera looking down the axis sees the top), compliance included: exactly the
        level pad's where the pose is level. The ray is marched in ``AXIS_MARCH_STEP`` steps up to the
        object's highest point (at most ``AXIS_REACH`` pad radii), then the step holding the last exit is
        refined by bracketed secant (Illinois) steps: the first is exact on a flat top, a second on a dome.
        """
        rotation = quaternion_matrix(pose.quaternion())
        axis = rotation[:, 2]
        h = np.zeros(len(self.pad_surface), dtype=np.float32)
        if pose.z - float(np.hypot(axis[0], axis[1])) * self.sample_reach > self.top:
            return h  # the pad's lowest point is above the object's highest: no contact
        heights = self._world_heights(pose)
        pad = self.pad_surface.astype(float)
        start = np.array([pose.x, pose.y, pose.z])[:, None] + rotation @ np.vstack([self.sample_x, self.sample_y, pad])
        below = np.flatnonzero(start[2] < self.top)  # rays starting above the object's top meet nothing
        if len(below) == 0:
            return h
        x0, y0, z0 = start[:, below]

        def gap(s: np.ndarray, rows: np.ndarray | slice = slice(None)) -> np.ndarray:
            """Height above the top of the rays ``rows`` s up the axis from their pad points (negative: inside);
            ``s`` (rows,) or (rows, marks)."""
            ds = s if s.ndim == 1 else s.T
            x = (x0[rows] + axis[0] * ds).T if s.ndim > 1 else x0[rows] + axis[0] * s
            y = (y0[rows] + axis[1] * ds).T if s.ndim > 1 else y0[rows] + axis[1] * s
            z = (z0[rows] + axis[2] * ds).T if s.ndim > 1 else z0[rows] + axis[2] * s
            return z - heights(x, y)

        # March up each ray in steps of AXIS_MARCH_STEP to where it last leaves the object (a wall it passes
        # through lower down is hidden, as from a depth camera looking down the axis), then refine.
        step = AXIS_MARCH_STEP
        reach = min(float(np.max((self.top - z0) / axis[2])), AXIS_REACH * self.pad_radius) + step
        marks = np.arange(int(np.ceil(reach / step)) + 2) * step
        gaps = gap(np.broadcast_to(marks, (len(below), len(marks))))
        met = np.flatnonzero((gaps < 0).any(axis=1))
        if len(met) == 0:
            return h
        inside, gaps = below[met], gaps[met]
        count = len(inside)
        last = len(marks) - 1 - np.argmax(gaps[:, ::-1] < 0, axis=1)
        rows = np.arange(count)
        last = np.minimum(last, len(marks) - 2)  # still inside at the reach: the bracket's top end reads it
        low, g_low = marks[last], gaps[rows, last]
        high, g_high = marks[last + 1], np.maximum(gaps[rows, last + 1], 0.0)
        spread = g_high - g_low
        s, side = high - g_high * (high - low) / np.where(spread > 0, spread, 1.0), np.zeros(count)
        for _ in range(AXIS_ITERATIONS):
            g = gap(s, met)
            if np.abs(g).max() < AXIS_TOLERANCE:
                break
            above = g > 0
            # Illinois: when the same end moves twice running, halve the other end's gap (the bracket shrinks fast).
            g_low = np.where(above & (side > 0), g_low / 2, g_low)
            g_high = np.where(~above & (side < 0), g_high / 2, g_high)
            high, g_high = np.where(above, s, high), np.where(above, g, g_high)
            low, g_low = np.where(above, low, s), np.where(above, g_low, g)
            side = np.where(above, 1.0, -1.0)
            spread = g_high - g_low
            s = high - g_high * (high - low) / np.where(spread > 0, spread, 1.0)
        h[inside] = s
        if self.indent_scale != 1.0:
            h *= np.float32(self.indent_scale)
        return h

    def _world_heights(self, pose: Pose):  # noqa: ANN202 - an (x, y) -> height function
        """The object's top height at world (x, y) points near the pad: the raster, or a level render of the
        depth camera around the pose, ``AXIS_RENDER_SCALE`` pad radii wide (the rays of a tilted pad leave
        its footprint)."""
        if self._height_map is not None:
            return lambda x, y: self._height_map.sample(x, y).astype(float)
        radius = AXIS_RENDER_SCALE * self.pad_radius
        key = (pose.x, pose.y, pose.yaw, radius)
        if key != self._local_key:
            now = self.world.sensor_pose  # a level render needs only x, y and yaw: a tilt jitter moves nothing
            if (now.x, now.y, now.z, now.yaw) != (pose.x, pose.y, pose.z, pose.yaw):
                self.world.set_sensor_pose(pose)
            pixels = int(np.ceil(2 * radius / self.cell))
            image = self.world.render_depth(pixels, level=True, radius=radius)
            cell = 2 * radius / pixels
            self._local = HeightMap(image[::-1].astype(np.float64), (cell / 2 - radius, cell / 2 - radius), cell)
            self._local_key = key
        c, s, local = np.cos(pose.yaw), np.sin(pose.yaw), self._local

        def heights(x: np.ndarray, y: np.ndarray) -> np.ndarray:
            dx, dy = x - pose.x, y - pose.y
            return local.sample(c * dx + s * dy, -s * dx + c * dy).astype(float)

        return heights

    def depth_grid(self, h: np.ndarray) -> np.ndarray:
        """The samples ``h`` laid out on the ``grid_size`` square (row 0 = sensor +y), 0 outside the pad."""
        grid = np.zeros(self.inside.shape, dtype=np.float32)
        grid[self.inside] = h
        return grid


def quaternion_matrix(quaternion: np.ndarray) -> np.ndarray:
    """The 3 × 3 rotation matrix of a unit (w, x, y, z) quaternion (columns: the rotated frame's axes)."""
    w, x, y, z = quaternion
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])
