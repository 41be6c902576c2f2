"""N simulated TacTips forming their frames in one call: ``TactipSim``'s model vectorised over sensors.

A :class:`TactipBatch` is built from one :class:`~touchlab.sensor.tactip_sim.TactipSim` (its pins,
membrane operator, drape, camera and object raster) and holds N independent sensor states: each
member's shear, press and edge shear, motion history, tilt jitter and noise generator, exactly as a
``TactipSim`` of its own would. ``read(poses)`` forms the N frames at N sensor poses: the object's
height under each pad (one raster lookup for all), the drape (OpenCV's distance transform per pad,
the rest vectorised), the membrane field (one sparse matrix product), the shear updates
and pin tips in numpy, and the pin images through :class:`~touchlab.sensor.batch_draw.BatchDrawer`.

Member i's frames equal those of a ``TactipSim`` reset with the same seed and read at the same
poses: the pins to floating-point rounding, the pixels but where dots overlap or the uint8
rounding of OpenCV's blending differs (tests/test_tactip_batch.py states the tolerance).
"""
from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from touchlab.errors import TouchlabError
from touchlab.object.surface import SurfaceObject
from touchlab.pose import wrap_angle
from touchlab.sensor.batch_draw import CHUNK, BatchDrawer
from touchlab.sensor.tactip_sim import CONTACT_UPLIFT, MAX_TILT_DEG, TactipSim

POSE_FIELDS = ("x", "y", "z", "roll", "pitch", "yaw")  # the columns of a poses array, as Pose.as_array


class DrapeBatch:
    """``membrane.Drape`` for many indentations at once: OpenCV's labelled distance transform per pad (as
    ``Drape`` calls it: a mosaic of the grids is slower, its free rows between grids cost the most),
    everything around it vectorised over the pads.

    With ``DIST_LABEL_PIXEL`` OpenCV numbers the zero (contact) cells 1, 2, ... in raster order, and the
    samples are the grid's inside cells in raster order, so a pad's label k names its k-th contact
    sample: the nearest contact's depth is read from the pads' contact depths laid end to end.
    """

    def __init__(self, inside: np.ndarray, cell: float, length: float) -> None:
        self.inside = inside
        self.length = float(length)
        self._decay = np.float32(-cell / length) if length > 0 else np.float32(0)
        self._at = np.flatnonzero(inside.ravel())  # the samples' cells in the grid, in raster order
        self._buffers: dict[str, np.ndarray] = {}

    def _buffer(self, name: str, size: int, dtype: type) -> np.ndarray:
        """A reused flat work array of at least ``size`` elements (fresh memory every call costs page faults)."""
        held = self._buffers.get(name)
        if held is None or held.size < size:
            held = self._buffers[name] = np.empty(size, dtype=dtype)
        return held[:size]

    def __call__(self, h: np.ndarray) -> np.ndarray:
        """Draped ``h`` ``[N, samples]`` (each row as ``Drape`` gives it; rows with no contact unchanged)."""
        if self.length <= 0 or not len(h):
            return h
        touching = h > 0
        some = touching.any(axis=1)
        pads = np.flatnonzero(some)
        if not len(pads):
            return h
        rows, cols = self.inside.shape
        cells = rows * cols
        count = len(pads)
        free = self._buffer("free", count * cells, np.uint8).reshape(count, cells)
        free.fill(1)
        free[:, self._at] = ~(touching if count == len(h) else touching[pads])
        free = free.reshape(count, rows, cols)
        distance = self._buffer("distance", count * cells, np.float32).reshape(count, rows, cols)
        labels = self._buffer("labels", count * cells, np.int32).reshape(count, rows, cols)
        for i in range(count):
            cv2.distanceTransformWithLabels(free[i], cv2.DIST_L2, cv2.DIST_MASK_5, dst=distance[i], labels=labels[i],
                                            labelType=cv2.DIST_LABEL_PIXEL)
        touched, contacts = (h, touching) if count == len(h) else (h[pads], touching[pads])
        depths = touched[contacts]  # each pad's contact depths in raster order, pad after pad
        found = contacts.sum(axis=1)
        first = np.cumsum(found) - found - 1  # label k of pad i: depths[first[i] + k]
        label = np.take(labels.reshape(count, cells), self._at, axis=1)
        label += first.astype(np.int32)[:, None]
        draped = np.take(depths, label)
        fall = np.take(distance.reshape(count, cells), self._at, axis=1)
        fall *= self._decay
        draped *= np.exp(fall, out=fall)
        np.maximum(draped, touched, out=draped)
        if count == len(h):
            return draped
        out = h.copy()
        out[pads] = draped  # no contact: Drape returns the (zero) indentation itself
        return out


class TactipBatch:
    """``count`` independent copies of ``sensor`` (a :class:`TactipSim` with ``height_source=raster`` and
    ``output=pins``) that form their frames together.

    Per-member state (first axis: member): ``shear``, ``press_shear``, ``edge_shear`` ``[N, pins, 2]`` (m),
    ``tilt`` ``[N, 2]`` (rad), ``last_pins`` ``[N, pins, 2]`` (pixels), ``last_uplift`` ``[N, pins]`` (m).
    ``reset(seeds)`` starts members afresh as ``TactipSim.reset(seed)`` does; ``read(poses)`` takes
    ``[N, 6]`` poses (columns ``POSE_FIELDS``, m and rad) and returns ``[N, H, W]`` uint8 frames.
    """

    def __init__(self, sensor: TactipSim, count: int, seeds: Sequence[int] | None = None) -> None:
        if sensor.height_source != "raster" or sensor.output != "pins":
            raise TouchlabError(f"sensor {sensor.name}: the batched renderer needs sensor.height_source=raster and "
                                f"sensor.output=pins (got {sensor.height_source}, {sensor.output})")
        if sensor.release_length > 0:
            raise TouchlabError(f"sensor {sensor.name}: the batched renderer does not model release_length_mm; "
                                "set sensor.release_length_mm=0 or read the sensors one by one")
        if sensor.shear_frame != "yaw" or sensor.shear_spreader is not None or sensor.gel_flow or sensor.depth_offset:
            raise TouchlabError(f"sensor {sensor.name}: the batched renderer models the sliding shear of shear_frame=yaw "
                                f"on the contact's pins only, without gel flow or a depth offset (got shear_frame={sensor.shear_frame}, "
                                f"shear_spread_mm={sensor.shear_spread / 1e-3:g}, gel_flow={sensor.gel_flow:g}, "
                                f"depth_offset_mm={sensor.depth_offset / 1e-3:g}); set those keys back or read the sensors one by one")
        if isinstance(sensor.world.obj, SurfaceObject):
            raise TouchlabError(f"sensor {sensor.name}: the batched renderer models laminae (a tilt as a plane added to "
                                f"the pad); object={sensor.world.obj.name} is a 3-D surface: read the sensors one by one")
        if int(count) < 1:
            raise TouchlabError(f"a sensor batch needs at least one member, got count={count!r}")
        self.sensor = sensor
        self.count = int(count)
        self.image_shape = sensor.image_shape
        pins = len(sensor.lattice)
        self._contact = sensor.contact
        self._height_map = sensor.contact._height_map
        self._drape = DrapeBatch(sensor.contact.inside, sensor.contact.cell, sensor.drape.length)
        self._drawer = BatchDrawer(sensor.camera, float(sensor.reference_dot_radii.max()))
        self._reference = sensor.reference_image()
        self.shear = np.zeros((self.count, pins, 2))
        self.press_shear = np.zeros((self.count, pins, 2))
        self.edge_shear = np.zeros((self.count, pins, 2))
        self.tilt = np.zeros((self.count, 2))
        self.last_pins = np.repeat(sensor.reference_pins[None], self.count, axis=0)
        self.last_uplift = np.zeros((self.count, pins))
        self._prev = np.zeros((self.count, 6))
        self._has_prev = np.zeros(self.count, dtype=bool)
        self._heights = np.zeros((self.count, len(sensor.contact)), dtype=np.float32)
        self._heights_key = np.full((self.count, 3), np.nan)
        self._rngs = [np.random.default_rng(0) for _ in range(self.count)]
        self._fields: list[dict[tuple[float, ...], np.ndarray]] = [{} for _ in range(self.count)]
        self._fields_place = np.full((self.count, 3), np.nan)  # the (x, y, yaw) each member's fields were formed at
        self.reset(list(range(self.count)) if seeds is None else seeds)

    def reset(self, seeds: Sequence[int | None], members: Sequence[int] | np.ndarray | None = None) -> None:
        """Start ``members`` (default all) afresh, each with its seed (None: keep its noise stream), as
        ``TactipSim.reset``: no shear or motion history, a new tilt jitter."""
        members = np.arange(self.count) if members is None else np.asarray(members, dtype=int).reshape(-1)
        if len(seeds) != len(members):
            raise TouchlabError(f"reset got {len(seeds)} seeds for {len(members)} members")
        jitter = self.sensor.tilt_jitter
        for member, seed in zip(members.tolist(), seeds):
            if seed is not None:
                self._rngs[member] = np.random.default_rng(seed)
            self.tilt[member] = self._rngs[member].uniform(-jitter, jitter, size=2)
        self.shear[members] = 0.0
        self.press_shear[members] = 0.0
        self.edge_shear[members] = 0.0
        self._has_prev[members] = False

    def _object_heights(self, poses: np.ndarray) -> np.ndarray:
        """Object heights under each pad ``[N, samples]``, sampled again only for members whose x, y or yaw moved."""
        key = poses[:, [0, 1, 5]]
        moved = np.flatnonzero(~(key == self._heights_key).all(axis=1))
        if len(moved):
            x, y, yaw = key[moved, 0, None], key[moved, 1, None], key[moved, 2, None]
            c, s = np.cos(yaw), np.sin(yaw)
            sx, sy = self._contact.sample_x, self._contact.sample_y
            self._heights[moved] = self._height_map.sample(x + c * sx - s * sy, y + s * sx + c * sy)
            self._heights_key[moved] = key[moved]
        return self._heights

    def indentation(self, poses: np.ndarray) -> np.ndarray:
        """Penetration ``[N, samples]`` (m, float32) of the object into each pad, as ``TactipSim.indentation``."""
        roll = poses[:, 3] + self.tilt[:, 0]
        pitch = poses[:, 4] + self.tilt[:, 1]
        too_far = np.hypot(roll, pitch) > self.sensor.max_tilt + 1e-12
        if too_far.any():
            member = int(np.flatnonzero(too_far)[0])
            raise TouchlabError(
                f"sensor {self.sensor.name} (batch member {member}): a tilt of roll {np.degrees(roll[member]):.1f}°, "
                f"pitch {np.degrees(pitch[member]):.1f}° exceeds the {MAX_TILT_DEG:g}° the simulated pad represents")
        contact = self._contact
        h = np.zeros((self.count, len(contact)), dtype=np.float32)
        near = np.flatnonzero(~(poses[:, 2] - (np.abs(roll) + np.abs(pitch)) * contact.sample_reach > contact.top))
        if len(near):
            pad = contact.pad_surface[None] + poses[near, 2, None].astype(np.float32)
            tilted = np.flatnonzero((roll[near] != 0) | (pitch[near] != 0))
            if len(tilted):  # as PadContact: the tilt's plane is added only to a tilted pad
                t = near[tilted]
                pad[tilted] += (roll[t, None] * contact.sample_y - pitch[t, None] * contact.sample_x).astype(np.float32)
            pressed = self._object_heights(poses)[near] - pad
            np.maximum(pressed, 0.0, out=pressed)
            if contact.indent_scale != 1.0:
                pressed *= np.float32(contact.indent_scale)
            h[near] = pressed
        return h

    def read(self, poses: np.ndarray) -> np.ndarray:
        """The frames ``[N, H, W]`` uint8 at ``poses`` ``[N, 6]``; updates each member's shear from its last read's pose."""
        poses = np.asarray(poses, dtype=float)
        if poses.shape != (self.count, 6):
            raise TouchlabError(f"read needs poses of shape ({self.count}, 6) (columns {', '.join(POSE_FIELDS)}), "
                                f"got {poses.shape}")
        h = self.indentation(poses)
        sheared = (self.shear.any(axis=(1, 2)) | self.press_shear.any(axis=(1, 2)) | self.edge_shear.any(axis=(1, 2)))
        moving = h.any(axis=1) | sheared
        touched, resting = np.flatnonzero(moving), np.flatnonzero(~moving)
        images = np.empty((self.count, *self.image_shape), dtype=np.uint8)
        images[resting] = self._reference  # TactipSim._read_untouched: the clean reference (noise below)
        self.last_pins[resting] = self.sensor.reference_pins
        self.last_uplift[resting] = 0.0
        for start in range(0, len(touched), CHUNK):  # a chunk's buffers stay in the cache
            chunk = touched[start:start + CHUNK]
            ht = h[chunk]
            field = self._membrane_field(chunk, poses[chunk], ht)
            uplift = field[:, :len(self.sensor.lattice)]
            self._update_shear(chunk, poses[chunk], np.clip(uplift / CONTACT_UPLIFT, 0.0, 1.0), ht)
            uv, radius = self._project(self.pin_tips(field, chunk))
            self.last_uplift[chunk] = uplift
            self.last_pins[chunk] = uv
            images[chunk] = self._drawer.clean(uv, radius)
        self._prev[:] = poses
        self._has_prev[:] = True
        if self.sensor.camera.noise_std > 0:
            images = self._drawer.add_noise(images, self._drawer.noise_offsets(self._rngs))
        return images

    def _membrane_field(self, members: np.ndarray, poses: np.ndarray, h: np.ndarray) -> np.ndarray:
        """The membrane field ``[M, 3·pins]`` (uplift and its x, y gradient at the pins) of the ``members``' draped
        indentations ``h``, as ``TactipSim.read`` forms it.

        The indentation is a function of the pose and the tilt jitter alone, so a member's frame that repeats
        one of its earlier frames' (a tap's way up passes the depths of its way down) reuses that frame's
        field; a member's stored fields are dropped when its x, y or yaw moves (a new tap).
        """
        place = poses[:, [0, 1, 5]]
        for i in members[~(place == self._fields_place[members]).all(axis=1)].tolist():
            self._fields[i].clear()
        self._fields_place[members] = place
        keys = [tuple(key) for key in np.column_stack([poses[:, 2:5], self.tilt[members]]).tolist()]
        stored = [self._fields[i].get(key) for i, key in zip(members.tolist(), keys)]
        new = [j for j, field in enumerate(stored) if field is None]
        if len(new) == len(stored):
            field = self._field_of(h)
        else:
            field = np.empty((len(members), self.sensor.membrane_operator.shape[0]))
            if new:
                field[new] = self._field_of(h[new])
            for j, row in enumerate(stored):
                if row is not None:
                    field[j] = row
        for j in new:
            self._fields[int(members[j])][keys[j]] = field[j].copy()
        return field

    def _field_of(self, h: np.ndarray) -> np.ndarray:
        """The membrane field ``[M, 3·pins]`` of indentations ``h`` ``[M, samples]``: draped, then the operator."""
        return np.asarray(self.sensor.membrane_operator @ self._drape(h).T).T.astype(float)

    def _project(self, tips: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``PinCamera.project`` for ``[M, pins, 3]`` tips: pixels ``[M, pins, 2]`` and dot radii ``[M, pins]``."""
        camera = self.sensor.camera
        scale = camera.focal_px / (camera.camera_height - tips[..., 2])
        x, y = tips[..., 0], tips[..., 1]
        if camera.rotation:
            c, s = np.cos(camera.rotation), np.sin(camera.rotation)
            x, y = c * x - s * y, s * x + c * y
        uv = np.empty(tips.shape[:-1] + (2,))
        uv[..., 0] = camera.centre[0] + scale * x
        uv[..., 1] = camera.centre[1] - scale * y
        return uv, scale * camera.dot_radius

    def pin_tips(self, field: np.ndarray, members: np.ndarray) -> np.ndarray:
        """``TactipSim.pin_tips`` for the ``members``' fields ``[M, 3·pins]``: tips ``[M, pins, 3]`` (m)."""
        lattice, push = self.sensor.lattice, self.sensor.normal_push
        n = len(lattice)
        w, grad_x, grad_y = field[:, :n], field[:, n:2 * n], field[:, 2 * n:]
        normal = np.repeat(lattice.normal[None], len(field), axis=0)
        normal[..., 0] -= grad_x
        normal[..., 1] -= grad_y
        normal /= np.linalg.norm(normal, axis=2, keepdims=True)
        tips = lattice.base[None] + lattice.length * normal
        tips += (w * push)[..., None] * lattice.normal[None]
        tips[..., 2] += w * (1.0 - push)
        tips[..., :2] += self.shear[members] + self.press_shear[members] + self.edge_shear[members]
        return tips

    def _asymmetry(self, h: np.ndarray) -> np.ndarray:
        """``TactipSim.contact_asymmetry`` of each row of ``h`` ``[M, samples]``: ``[M, 2]``."""
        total = h.sum(axis=1).astype(float)
        centroid = np.column_stack([h @ self._contact.sample_x, h @ self._contact.sample_y])
        out = np.zeros((len(h), 2))
        some = total > 0
        centroid = centroid[some] / total[some, None]
        out[some] = centroid / np.maximum(np.hypot(centroid[:, 0], centroid[:, 1]), self.sensor.asymmetry_scale)[:, None]
        return out

    def _update_shear(self, members: np.ndarray, poses: np.ndarray, contact: np.ndarray, h: np.ndarray) -> None:
        """``TactipSim._update_shear`` for ``members`` at their ``poses`` with their pins' ``contact`` [M, pins]."""
        sim = self.sensor
        shear, press, edge = self.shear[members], self.press_shear[members], self.edge_shear[members]
        has_prev, prev = self._has_prev[members], self._prev[members]
        rise = np.where(has_prev, poses[:, 2] - prev[:, 2], 0.0)
        rising = rise != 0
        if sim.press_shear_max > 0:
            press = self._vertical_lag(press, sim.press_shear_max, sim.outward[None], rise, rising,
                                       sim.press_shear_length, contact)
        if sim.edge_shear_max > 0:
            direction = np.where(rising[:, None], self._asymmetry(h), 0.0)[:, None, :]
            edge = self._vertical_lag(edge, sim.edge_shear_max, direction, rise, rising, sim.edge_shear_length, contact)
        dx, dy = poses[:, 0] - prev[:, 0], poses[:, 1] - prev[:, 1]
        c, s = np.cos(poses[:, 5]), np.sin(poses[:, 5])
        local = np.column_stack([c * dx + s * dy, -s * dx + c * dy])
        distance = np.hypot(local[:, 0], local[:, 1])
        twist = wrap_angle(poses[:, 5] - prev[:, 5])
        twisting = has_prev & (twist != 0)
        sliding = has_prev & ~twisting & (distance > 0)
        if twisting.any():
            t = np.flatnonzero(twisting)
            moves = local[t, None, :] + twist[t, None, None] * sim.twist_arm[None]
            step = np.hypot(moves[..., 0], moves[..., 1])
            moving = step > 0
            way = np.divide(moves, step[..., None], out=np.zeros_like(moves), where=moving[..., None])
            target = -sim.shear_max * contact[t, :, None] * way
            fade = np.exp(-step / sim.shear_length)[..., None]
            shear[t] = np.where(moving[..., None], target + (shear[t] - target) * fade, shear[t])
            press[t] *= fade
            edge[t] *= fade
        if sliding.any():
            m = np.flatnonzero(sliding)
            target = -sim.shear_max * contact[m, :, None] * (local[m] / distance[m, None])[:, None, :]
            fade = np.exp(-distance[m] / sim.shear_length)[:, None, None]
            shear[m] = target + (shear[m] - target) * fade
            press[m] *= fade
            edge[m] *= fade
        shear[contact <= 0] = 0.0
        self.shear[members], self.press_shear[members], self.edge_shear[members] = shear, press, edge

    @staticmethod
    def _vertical_lag(shear: np.ndarray, peak: float, direction: np.ndarray, rise: np.ndarray, rising: np.ndarray,
                      length: float, contact: np.ndarray) -> np.ndarray:
        """``tactip_sim._vertical_lag`` for ``[M, pins, 2]`` shears with one rise per member."""
        if rising.any():
            r = np.flatnonzero(rising)
            dirs = direction if len(direction) == 1 else direction[r]
            target = -np.sign(rise[r])[:, None, None] * peak * contact[r, :, None] * dirs
            shear[r] = target + (shear[r] - target) * np.exp(-np.abs(rise[r]) / length)[:, None, None]
        shear[contact <= 0] = 0.0
        return shear
