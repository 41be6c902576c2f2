"""Fast simulated TacTip (docs/design.md): rigid hemispherical pad, 127 pins (hexagonal grid or concentric
rings), membrane, shear, camera.

Each frame: sample the object's height under the pad on a grid in the sensor frame (from the
object's height raster, or from the world's orthographic depth camera), take the penetration of the
pad (both the shared contact geometry, ``touchlab.sensor.contact.PadContact``), drape the skin past the object's edges (``membrane.Drape``), smooth it into a membrane uplift
and its gradient at the pins with precomputed (pins × samples) matrices, move and tilt each pin,
add friction-limited shear while sliding and while pressing or lifting (the skin's hysteresis
between loading and unloading: radially about the pad's axis, and along the contact's asymmetry
at an edge), and photograph the pin tips with a pinhole camera inside
the tip.

Frame and image conventions: the sensor frame has its origin at the pad tip, x along the sensor's
yaw direction and z up the sensor axis. Sensor +x maps to image right (column increasing) and
sensor +y to image up (row decreasing). Pin coordinates (``reference_pins``, ``last_pins``) are
(column, row) in pixels. With the sensor at p + r·n (n the edge's outward normal) and
yaw = angle(n) + θ, the object lies at sensor x < −r: at θ = 0 it fills the left of the image.
"""
from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np
from scipy import sparse
from scipy.spatial import cKDTree

from touchlab.errors import SafetyLimitError, TouchlabError
from touchlab.pose import Pose, wrap_angle
from touchlab.pose3d import rotation_matrix, sensor_axis
from touchlab.sensor.base import PAD_RADIUS, SensorBackend
from touchlab.sensor.contact import HEIGHT_SOURCES, PadContact
from touchlab.sensor.draw import PinCamera
from touchlab.sensor.membrane import Drape
from touchlab.sensor.pins import PIN_LAYOUTS, PinLattice, pin_lattice, planar_layout
from touchlab.world import World

MM = 1e-3
CONTACT_UPLIFT = 0.2 * MM  # membrane uplift at which a pin counts as fully in contact (for shear)
KERNEL_CUTOFF = 3.5  # membrane kernel support in σ (weights beyond are < 0.3 % of the peak)
# Largest sensor tilt (roll and pitch combined) the pad model represents. On a lamina the tilt enters
# as a plane added to the pad's surface (small-angle), which places the lowest point of a pad tilted
# 40° about 12 % short of the rigid sphere's (at 25°, 3 %); on a 3-D surface object the penetration is
# measured along the sensor's axis (PadContact.axis_indentation), exact at any tilt. Further over, the
# contact leaves the pin field.
MAX_TILT_DEG = 40.0
OUTPUTS = ("pins", "depth")
SHEAR_FRAMES = ("yaw", "sensor")  # what the sliding shear follows: the motion across the table turned by yaw | in the tilted sensor's frame
JITTER_STREAM = 7  # the pin jitter's generator is seeded by (seed, JITTER_STREAM)


def _check(key: str, value: float, low: float, high: float = np.inf, *, low_open: bool = False) -> float:
    """Return ``value`` as a float, or raise naming the config key, the value and the allowed range."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise TouchlabError(f"sensor key {key}={value!r} must be a number") from None
    ok = (number > low if low_open else number >= low) and number <= high
    if not ok:
        bracket = "(" if low_open else "["
        raise TouchlabError(f"sensor key {key}={value!r} is out of range; allowed {bracket}{low}, {high}]")
    return number


def _choice(key: str, value: str, options: Sequence[str]) -> str:
    if value not in options:
        raise TouchlabError(f"sensor key {key}={value!r} is not valid; choose one of: {', '.join(options)}")
    return value


def _ring_pins(ring_pins: Sequence[int] | None, rings: int, layout: str) -> list[int] | None:
    """``ring_pins`` checked: None (6·k pins on ring k), or one positive pin count per ring of the rings layout."""
    if ring_pins is None:
        return None
    counts = list(ring_pins) if isinstance(ring_pins, Sequence) and not isinstance(ring_pins, str) else None
    if layout != "rings":
        raise TouchlabError(f"sensor key ring_pins={ring_pins!r} applies to pin_layout=rings only; "
                            f"set pin_layout=rings or ring_pins=null")
    whole = counts is not None and all(isinstance(c, int) and not isinstance(c, bool) and c >= 1 for c in counts)
    if not whole or len(counts) != rings:
        raise TouchlabError(f"sensor key ring_pins={ring_pins!r} must list {rings} positive whole numbers, the pins "
                            f"on each of the pin_rings={rings} rings around the centre pin (null: 6·k on ring k)")
    return counts


def _jittered(flat: np.ndarray, std: float, seed: int) -> np.ndarray:
    """Planar pin places each moved by a Gaussian offset of ``std`` (planar units) in x and y, drawn from
    the sensor's seed (a stream of its own, apart from the noise), so a seed gives one skin."""
    rng = np.random.default_rng([int(seed), JITTER_STREAM])
    return flat + std * rng.standard_normal(flat.shape)


def _vertical_lag(shear: np.ndarray, peak: float, direction: np.ndarray, rise: float, length: float,
                  contact: np.ndarray) -> np.ndarray:
    """A pressing/lifting shear after ``rise`` (m) of vertical travel: it lags over ``length`` towards
    ``peak · contact · direction`` on the way down and the opposite on the way up; pins out of
    contact carry none (the press and the edge shear share it)."""
    if rise:
        target = -np.sign(rise) * peak * contact[:, None] * direction
        shear = target + (shear - target) * np.exp(-abs(rise) / length)
    shear[contact <= 0] = 0.0
    return shear


class TactipSim(SensorBackend):
    """The fast phenomenological TacTip; constructor keys are those of ``conf/sensor/tactip_sim.yaml``.

    Attributes others use: ``reference_pins`` and ``last_pins`` ((127, 2) pixel coordinates with no
    contact / of the last frame), ``last_uplift`` (membrane uplift at each pin, m), ``shear``
    ((127, 2) sensor-frame shear, m), ``press_shear`` and ``edge_shear`` (the same, from pressing and
    lifting: radial, and along the contact's asymmetry), ``tilt``
    ((roll, pitch) jitter drawn at the last reset, rad), ``max_tilt`` (the largest tilt it
    represents, rad; ``check_tilt`` refuses more). The batched renderer (``touchlab.sensor.tactip_batch``)
    shares the model's constants: ``membrane_operator``, ``drape``, ``asymmetry_scale``, ``outward`` (each
    pin base's unit radial direction) and ``twist_arm`` (its motion per radian of yaw).
    """

    needs_world = True

    def __init__(
        self,
        world: World,
        name: str = "tactip_sim",
        pad_radius_mm: float = PAD_RADIUS / MM,
        pin_rings: int = 6,
        pin_layout: str = "hex",
        ring_pins: Sequence[int] | None = None,
        pin_jitter_mm: float = 0.0,
        max_polar_deg: float = 65.0,
        pin_length_mm: float = 3.0,
        membrane_sigma_mm: float = 2.0,
        drape_length_mm: float = 0.0,
        sample_spacing_mm: float = 0.75,
        height_source: str = "raster",
        output: str = "pins",
        image_size: Sequence[int] = (128, 128),
        shear_max_mm: float = 1.0,
        shear_length_mm: float = 2.0,
        shear_frame: str = "yaw",
        shear_spread_mm: float = 0.0,
        gel_flow: float = 0.0,
        skin_give: float = 0.0,
        depth_offset_mm: float = 0.0,
        press_shear_mm: float = 0.0,
        press_shear_length_mm: float = 0.5,
        edge_shear_mm: float = 0.0,
        edge_shear_length_mm: float = 0.5,
        release_length_mm: float = 0.0,
        normal_push: float = 0.0,
        tilt_jitter_deg: float = 0.0,
        noise_std: float = 3.0,
        blur_px: float = 0.8,
        seed: int = 0,
        camera_height_mm: float = 30.0,
        dot_radius_mm: float = 0.6,
        depth_max_mm: float = 6.0,
        brightness_gain: float = 1.0,
        brightness_offset: float = 0.0,
        image_scale: float = 1.0,
        image_rotation_deg: float = 0.0,
    ) -> None:
        self.name = name
        self.world = world
        radius = _check("pad_radius_mm", pad_radius_mm, 0, 200, low_open=True) * MM
        rings = int(_check("pin_rings", pin_rings, 1, 30))
        if rings != pin_rings:
            raise TouchlabError(f"sensor key pin_rings={pin_rings!r} must be a whole number in [1, 30]")
        layout = _choice("pin_layout", pin_layout, PIN_LAYOUTS)
        counts = _ring_pins(ring_pins, rings, layout)
        jitter = _check("pin_jitter_mm", pin_jitter_mm, 0, pad_radius_mm / 4) * MM
        max_polar = np.radians(_check("max_polar_deg", max_polar_deg, 0, 90, low_open=True))
        length = _check("pin_length_mm", pin_length_mm, 0, 0.5 * pad_radius_mm) * MM
        sigma = _check("membrane_sigma_mm", membrane_sigma_mm, 0, pad_radius_mm, low_open=True) * MM
        drape = _check("drape_length_mm", drape_length_mm, 0, pad_radius_mm) * MM
        spacing = _check("sample_spacing_mm", sample_spacing_mm, 0, pad_radius_mm / 4, low_open=True) * MM
        self.height_source = _choice("height_source", height_source, HEIGHT_SOURCES)
        self.output = _choice("output", output, OUTPUTS)
        if len(image_size) != 2:
            raise TouchlabError(f"sensor key image_size={list(image_size)!r} must be [height, width]")
        shape = tuple(int(_check("image_size", s, 8, 4096)) for s in image_size)
        self.shear_max = _check("shear_max_mm", shear_max_mm, 0, pad_radius_mm) * MM
        self.shear_length = _check("shear_length_mm", shear_length_mm, 0, 1000, low_open=True) * MM
        self.shear_frame = _choice("shear_frame", shear_frame, SHEAR_FRAMES)
        self.shear_spread = _check("shear_spread_mm", shear_spread_mm, 0, 2 * pad_radius_mm) * MM
        self.gel_flow = _check("gel_flow", gel_flow, -100, 100)
        self.skin_give = _check("skin_give", skin_give, 0, 0.95)
        self.depth_offset = _check("depth_offset_mm", depth_offset_mm, -pad_radius_mm / 4, pad_radius_mm / 4) * MM
        self.press_shear_max = _check("press_shear_mm", press_shear_mm, 0, pad_radius_mm) * MM
        self.press_shear_length = _check("press_shear_length_mm", press_shear_length_mm, 0, 1000, low_open=True) * MM
        self.edge_shear_max = _check("edge_shear_mm", edge_shear_mm, 0, pad_radius_mm) * MM
        self.edge_shear_length = _check("edge_shear_length_mm", edge_shear_length_mm, 0, 1000, low_open=True) * MM
        self.release_length = _check("release_length_mm", release_length_mm, 0, 1000) * MM
        self.normal_push = _check("normal_push", normal_push, 0, 1)
        self.tilt_jitter = np.radians(_check("tilt_jitter_deg", tilt_jitter_deg, 0, 10))
        noise = _check("noise_std", noise_std, 0, 100)
        blur = _check("blur_px", blur_px, 0, 10)
        camera_height = _check("camera_height_mm", camera_height_mm, pad_radius_mm, 10 * pad_radius_mm,
                               low_open=True) * MM
        dot_radius = _check("dot_radius_mm", dot_radius_mm, 0, pad_radius_mm / 4, low_open=True) * MM
        self.depth_max = _check("depth_max_mm", depth_max_mm, 0, pad_radius_mm, low_open=True) * MM
        looks = {"brightness_gain": _check("brightness_gain", brightness_gain, 0, 10, low_open=True),
                 "brightness_offset": _check("brightness_offset", brightness_offset, -255, 255),
                 "rotation": np.radians(_check("image_rotation_deg", image_rotation_deg, -180, 180))}
        scale = _check("image_scale", image_scale, 0, 10, low_open=True)
        self.pad_radius = radius
        flat = planar_layout(layout, rings, counts)
        self.lattice: PinLattice = pin_lattice(radius, rings, max_polar, length, flat)
        # the pins' image places and dot radii (pixels) with no contact: how large the pins look
        self.camera, self.reference_pins, self.reference_dot_radii = PinCamera.fitted(
            self.lattice.rest_tips, shape, camera_height, dot_radius, blur, noise, image_scale=scale, **looks)
        if jitter > 0:  # the camera stays fitted to the nominal pins: jitter moves pins, it does not rescale
            self.lattice = pin_lattice(radius, rings, max_polar, length,
                                       _jittered(flat, jitter * rings / (radius * max_polar), seed))
            self.reference_pins, self.reference_dot_radii = self.camera.project(self.lattice.rest_tips)

        self.contact = PadContact(world, radius, spacing, self.height_source)
        # the skin and gel take up a share of every press as the object's compliance does: the same scale
        self.contact.indent_scale *= 1.0 - self.skin_give
        self.membrane_operator = self._membrane_operator(self.contact.spread(sigma), self.contact.cell)
        self.drape = Drape(self.contact.inside, self.contact.cell, drape)
        self._clean_reference: np.ndarray | None = None
        self.last_pins = self.reference_pins.copy()
        self.last_uplift = np.zeros(len(self.lattice))
        self.last_indentation = np.zeros(len(self.contact), dtype=np.float32)
        self.shear = np.zeros((len(self.lattice), 2))
        self.press_shear = np.zeros((len(self.lattice), 2))
        self.edge_shear = np.zeros((len(self.lattice), 2))
        self.asymmetry_scale = sigma
        self._held = np.zeros(3 * len(self.lattice))
        base = self.lattice.base[:, :2]
        spread = np.linalg.norm(base, axis=1, keepdims=True)
        self.outward = np.divide(base, spread, out=np.zeros_like(base), where=spread > 0)
        self.twist_arm = np.column_stack([-base[:, 1], base[:, 0]])  # a pin base's motion per radian of yaw
        self.shear_spreader = self._spreader(self.shear_spread)
        self.gel_shift = np.zeros(2)
        self.max_tilt = np.radians(MAX_TILT_DEG)
        self.tilt = (0.0, 0.0)
        self._prev_pose: Pose | None = None
        self._rng = np.random.default_rng(seed)
        self.reset(seed)

    def _membrane_operator(self, sigma: float, cell: float) -> sparse.csr_matrix:
        """(3·pins × samples) matrix giving uplift w and its x, y gradient at each pin from h.

        The Gaussian is cut off at KERNEL_CUTOFF·σ, so the matrix is sparse and one frame costs a
        sparse matrix-vector product (no BLAS threads). Only the samples within the cutoff of each pin
        are visited (a k-d tree), so building a sensor per tap (domain randomisation) stays cheap.
        """
        n = len(self.lattice)
        cutoff2 = (KERNEL_CUTOFF * sigma) ** 2
        samples = np.column_stack([self.contact.sample_x, self.contact.sample_y])
        near = cKDTree(samples).query_ball_point(self.lattice.base[:, :2], 1.001 * KERNEL_CUTOFF * sigma)
        rows = np.repeat(np.arange(n), [len(found) for found in near])
        cols = np.concatenate([np.sort(np.asarray(found, dtype=np.int64)) for found in near])
        dx = self.lattice.base[rows, 0] - self.contact.sample_x[cols]
        dy = self.lattice.base[rows, 1] - self.contact.sample_y[cols]
        d2 = dx**2 + dy**2
        inside = ~(d2 > cutoff2)
        rows, cols, dx, dy, d2 = rows[inside], cols[inside], dx[inside], dy[inside], d2[inside]
        kernel = np.exp(-d2 / (2 * sigma**2)) * cell**2 / (2 * np.pi * sigma**2)
        values = np.concatenate([kernel, -dx / sigma**2 * kernel, -dy / sigma**2 * kernel]).astype(np.float32)
        all_rows = np.concatenate([rows, rows + n, rows + 2 * n])
        nonzero = values != 0  # as a dense matrix's conversion keeps them (a pin level with a sample: no gradient)
        all_rows, values = all_rows[nonzero], values[nonzero]
        indptr = np.concatenate([[0], np.cumsum(np.bincount(all_rows, minlength=3 * n))])
        return sparse.csr_matrix((values, np.tile(cols, 3)[nonzero], indptr), shape=(3 * n, len(samples)))

    def _spreader(self, width: float) -> np.ndarray | None:
        """(pins × pins) weights carrying the contact's shear to the skin around it: each pin takes the
        Gaussian-weighted (``width``, along the pad) mean of every pin's shear, as an elastic skin drags its
        neighbours along; None (each pin keeps its own) for width 0."""
        if width <= 0:
            return None
        base = self.lattice.base
        d2 = ((base[:, None, :] - base[None, :, :]) ** 2).sum(-1)
        weights = np.exp(-d2 / (2 * width ** 2))
        return weights / weights.sum(1, keepdims=True)

    @property
    def image_shape(self) -> tuple[int, int]:
        return self.camera.image_shape

    @property
    def pin_count(self) -> int:
        return len(self.lattice)

    def reset(self, seed: int | None = None) -> None:
        """Clear shear and the motion history, reseed the noise, draw a new roll/pitch tilt jitter."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self.shear[:] = 0.0
        self.press_shear[:] = 0.0
        self.edge_shear[:] = 0.0
        self._held[:] = 0.0
        self._prev_pose = None
        roll, pitch = self._rng.uniform(-self.tilt_jitter, self.tilt_jitter, size=2)
        self.tilt = (float(roll), float(pitch))

    def object_heights(self, pose: Pose) -> np.ndarray:
        """Object top-surface height (m above the table) at the sample points under the pad."""
        return self.contact.object_heights(pose)

    def check_tilt(self, roll: float, pitch: float) -> None:
        """Refuse a tilt (rad) beyond ``MAX_TILT_DEG``, which the pad model cannot represent: a safety limit,
        so a follow or an env episode that commands one ends as failed rather than crashing."""
        tilt = float(np.hypot(roll, pitch))
        if tilt > self.max_tilt + 1e-12:
            raise SafetyLimitError(
                f"sensor {self.name}: a tilt of roll {np.degrees(roll):.1f}°, pitch {np.degrees(pitch):.1f}° "
                f"({np.degrees(tilt):.1f}° in all) exceeds the {MAX_TILT_DEG:g}° the simulated pad represents; "
                "keep the task's pose_Rx and pose_Ry ranges (and shear_Rx, shear_Ry) within it, or a follow's "
                "commanded tilt (a follow ends there as failed)")

    def indentation(self, pose: Pose) -> np.ndarray:
        """Penetration h of the object into the pad at each sample (m), tilt (the pose's and the
        jitter's) and compliance included (``PadContact.indentation``: along the sensor's axis on a 3-D
        surface object, any 6-DoF pose)."""
        roll = pose.roll + self.tilt[0]
        pitch = pose.pitch + self.tilt[1]
        self.check_tilt(roll, pitch)
        if self.depth_offset:  # the pad sits depth_offset further up its own axis than the pose says
            x, y, z = np.array([pose.x, pose.y, pose.z]) + self.depth_offset * sensor_axis(pose)
            pose = pose.moved(x=float(x), y=float(y), z=float(z))
        return self.contact.indentation(pose, roll, pitch)

    def pin_tips(self, field: np.ndarray) -> np.ndarray:
        """Deformed pin tips (sensor frame, m) from the membrane field (w, ∂w/∂x, ∂w/∂y at the pins).

        tip = base + w·((1 − p)·ẑ + p·n) + L·(inward normal tilted by the uplift gradient) + shear, with
        p = ``normal_push``: 0 lifts the skin straight up, 1 pushes it along its inward normal n (as
        a soft skin pressed by an edge at the side of the pad is).
        """
        n = len(self.lattice)
        w, grad_x, grad_y = field[:n], field[n:2 * n], field[2 * n:]
        normal = self.lattice.normal.copy()
        normal[:, 0] -= grad_x
        normal[:, 1] -= grad_y
        normal /= np.linalg.norm(normal, axis=1, keepdims=True)
        tips = self.lattice.base + self.lattice.length * normal
        tips += (w * self.normal_push)[:, None] * self.lattice.normal
        tips[:, 2] += w * (1.0 - self.normal_push)
        shear = self.shear + self.press_shear + self.edge_shear
        tips[:, :2] += shear if self.shear_spreader is None else self.shear_spreader @ shear
        if self.gel_flow:
            tips[:, :2] += self.gel_shift
        return tips

    def _first_moment(self, h: np.ndarray) -> np.ndarray:
        """Σ h·(x, y) over the samples (sensor frame; m² per unit of cell area): where the indentation lies."""
        return np.array([h @ self.contact.sample_x, h @ self.contact.sample_y], dtype=float)

    def gel_flow_shift(self, h: np.ndarray) -> np.ndarray:
        """The whole skin's sideways move (m, sensor x, y) as the gel pressed out on one side of the pad flows to
        the other: ``−gel_flow`` times the indentation's first moment Σ h·(x, y)·cell² over π R³ (zero for a
        press centred on the pad; about 0.08 mm per unit of gel_flow at 3 mm deep and 10° of tilt)."""
        moment = self._first_moment(h) * self.contact.cell ** 2
        return -self.gel_flow * moment / (np.pi * self.pad_radius ** 3)

    def contact_asymmetry(self, h: np.ndarray) -> np.ndarray:
        """Sensor-frame (x, y) pointing from the pad's axis to the indentation's centroid, of length
        |centroid| / σ capped at 1: 0 for a press centred on the pad, 1 pointing at the object's side
        when an edge cuts the contact patch off-centre by more than the membrane's σ."""
        total = float(h.sum())
        if total <= 0:
            return np.zeros(2)
        centroid = self._first_moment(h) / total
        return centroid / max(float(np.hypot(*centroid)), self.asymmetry_scale)

    def _update_shear(self, pose: Pose, contact: np.ndarray, h: np.ndarray) -> None:
        """Friction-limited shear: lag towards −shear_max·(motion direction) over shear_length of travel.

        Pressing and lifting shear the contact radially: towards +press_shear_max outward (pressing)
        or inward (lifting), lagging over press_shear_length of vertical travel, so a tap's frames
        differ on the way down and up at the same depth. At an edge they also shear it sideways:
        towards the object's side (``contact_asymmetry``) by up to edge_shear_max while pressing and
        back towards the free side while lifting, lagging over edge_shear_length. Sliding hands the
        skin over to the sliding shear: both fade over shear_length of travel, as the sliding shear builds.
        """
        prev = self._prev_pose
        self._prev_pose = pose
        rise = 0.0 if prev is None else pose.z - prev.z
        if self.press_shear_max > 0:  # 0 turns it off: no work per frame
            self.press_shear = _vertical_lag(self.press_shear, self.press_shear_max, self.outward, rise,
                                             self.press_shear_length, contact)
        if self.edge_shear_max > 0:
            direction = self.contact_asymmetry(h)[None, :] if rise else np.zeros((1, 2))
            self.edge_shear = _vertical_lag(self.edge_shear, self.edge_shear_max, direction, rise,
                                            self.edge_shear_length, contact)
        if prev is not None:
            local = self._lateral_motion(pose, prev)
            distance = float(np.hypot(*local))
            twist = float(wrap_angle(pose.yaw - prev.yaw))
            if twist:
                self._slip(local[None, :] + twist * self.twist_arm, contact)
            elif distance > 0:
                target = -self.shear_max * contact[:, None] * (local / distance)[None, :]
                fade = np.exp(-distance / self.shear_length)
                self.shear = target + (self.shear - target) * fade
                self.press_shear *= fade
                self.edge_shear *= fade
        self.shear[contact <= 0] = 0.0

    def _lateral_motion(self, pose: Pose, prev: Pose) -> np.ndarray:
        """The sensor's motion since ``prev`` across its pad (m, sensor x and y), which the sliding shear lags:
        with ``shear_frame=yaw`` the motion across the table turned by the yaw; with ``sensor`` the whole
        motion in the tilted sensor's frame, so a tilted pad pressed straight down also slides across the
        contact (by sin(tilt) per unit of travel), as a real skin stuck to the surface is dragged."""
        if self.shear_frame == "yaw":
            dx, dy = pose.x - prev.x, pose.y - prev.y
            c, s = np.cos(pose.yaw), np.sin(pose.yaw)
            return np.array([c * dx + s * dy, -s * dx + c * dy])
        tilted = pose.moved(roll=pose.roll + self.tilt[0], pitch=pose.pitch + self.tilt[1])
        move = np.array([pose.x - prev.x, pose.y - prev.y, pose.z - prev.z])
        return (rotation_matrix(tilted).T @ move)[:2]

    def _slip(self, moves: np.ndarray, contact: np.ndarray) -> None:
        """The sliding shear when each pin's base moves by its own (x, y) (m, sensor frame), as in a
        yaw twist: every contacting pin lags against its own motion, as in a straight slide."""
        distance = np.hypot(moves[:, 0], moves[:, 1])
        moving = distance > 0
        direction = np.divide(moves, distance[:, None], out=np.zeros_like(moves), where=moving[:, None])
        target = -self.shear_max * contact[:, None] * direction
        fade = np.exp(-distance / self.shear_length)[:, None]
        self.shear = np.where(moving[:, None], target + (self.shear - target) * fade, self.shear)
        self.press_shear *= fade
        self.edge_shear *= fade

    def read(self) -> np.ndarray:
        """The frame at the world's current sensor pose (updates shear from the last read's pose)."""
        pose = self.world.sensor_pose
        h = self.indentation(pose)
        if not h.any() and not self.shear.any() and not self.press_shear.any() and not self.edge_shear.any():
            if self.release_length > 0:
                self._held[:] = 0.0  # nothing touches: the skin is free
            return self._read_untouched(pose, h)
        field = (self.membrane_operator @ self.drape(h)).astype(float)
        if self.release_length > 0:
            field = self._lag_release(pose, field, h)
        self.last_indentation = h
        if self.gel_flow:
            self.gel_shift = self.gel_flow_shift(h)
        self.last_uplift = field[: len(self.lattice)]
        self._update_shear(pose, np.clip(self.last_uplift / CONTACT_UPLIFT, 0.0, 1.0), h)
        uv, radius = self.camera.project(self.pin_tips(field))
        self.last_pins = uv
        if self.output == "depth":
            return self.depth_image(h, self._rng)
        return self.camera.draw(uv, radius, self._rng)

    def _lag_release(self, pose: Pose, field: np.ndarray, h: np.ndarray) -> np.ndarray:
        """On the way up the skin lets go of the object late: the membrane field relaxes towards the
        one the geometry gives over ``release_length`` of rise (pressing follows at once; once the
        object no longer touches the pad, the skin is free)."""
        prev, touching = self._prev_pose, bool(h.any())
        if prev is not None and pose.z > prev.z and touching:
            field = field + (self._held - field) * np.exp(-(pose.z - prev.z) / self.release_length)
        self._held = field if touching else np.zeros_like(field)
        return field

    def _read_untouched(self, pose: Pose, h: np.ndarray) -> np.ndarray:
        """No contact and no shear: the pins rest at the reference, so only fresh noise is drawn.

        Gives exactly the frame the full model would (same pins, same blur, same noise draw) at a
        fraction of the cost; about a third of a tap's frames are taken above the surface.
        """
        self._prev_pose = pose
        self.last_indentation = h
        self.last_uplift = np.zeros(len(self.lattice))
        self.last_pins = self.reference_pins
        if self._clean_reference is None:
            self._clean_reference = self.reference_image()
        return self.camera.add_noise(self._clean_reference, self._rng)

    def depth_image(self, h: np.ndarray, rng: np.random.Generator | None) -> np.ndarray:
        """Indentation as an image: 0 → 0, ``depth_max_mm`` → 255, same orientation as the pin image."""
        grid = self.contact.depth_grid(h * np.float32(255.0 / self.depth_max))
        rows, cols = self.image_shape
        image = cv2.resize(grid, (cols, rows), interpolation=cv2.INTER_LINEAR)
        return self.camera.finish(np.clip(image + 0.5, 0, 255).astype(np.uint8), rng)

    def reference_image(self) -> np.ndarray:
        """The noise-free frame with no contact (what ``read`` gives off the object with noise_std=0)."""
        if self.output == "depth":
            return np.zeros(self.image_shape, dtype=np.uint8)
        return self.camera.draw(self.reference_pins, self.reference_dot_radii, None)
