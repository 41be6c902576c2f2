"""Drawing many pin images at once: OpenCV's own anti-aliased dots as sprites, pasted with numpy.

``PinCamera.draw`` calls ``cv2.circle`` once per pin, which is most of a simulated TacTip frame's cost.
OpenCV rasterises a dot from its centre and radius in 1/16 pixel (``draw.SHIFT``), and the
result moved by whole pixels is the same dot moved, so a dot is fully given by its radius and
the centre's sub-pixel phase (16 × 16). :class:`DotSprites` draws each (radius, phase) dot once
with ``cv2.circle``; :meth:`BatchDrawer.clean` pastes them (``np.multiply.at`` of the background
each leaves showing, as OpenCV blends one dot over another) into one tall mosaic of the images,
mirrors each image's border into its frame and blurs the mosaic with one ``cv2.GaussianBlur``;
:meth:`BatchDrawer.add_noise` adds windows of the camera's noise bank. The result differs from
``PinCamera.draw`` only by uint8 rounding where two dots' edges overlap.
"""
from __future__ import annotations

import functools

import cv2
import numpy as np

from touchlab.errors import TouchlabError
from touchlab.sensor.draw import NOISE_BANK, SCALE, SHIFT, PinCamera

SPRITE_MARGIN = 2  # pixels around a dot's radius that its anti-aliased edge may reach
CHUNK = 64  # images handled together: their float buffers stay in the cache
MIN_DOT_RADIUS = 6.0  # pixels: the largest dot drawn is at least this (a pin tip pressed far towards the camera)
DOT_GROWTH = 2.5  # ... and at least this times the largest dot with no contact


def sprite_half(radius_px: float) -> int:
    """Half the side (pixels, beyond the centre pixel) of a patch holding a dot of ``radius_px``."""
    return int(np.ceil(radius_px)) + SPRITE_MARGIN


class DotSprites:
    """Every dot of grey ``dot_level`` on ``background`` a camera draws, by radius (1/16 px) and centre phase:
    its drawn pixels only.

    A sprite is the pixels a dot changes from the background: their flat offsets in an image ``cols``
    wide from the dot's whole-pixel centre, and how much of the background each leaves showing
    (``clear``: 1 − OpenCV's coverage), padded to one length per table with 1 (changes nothing).
    Dots drawn over each other multiply their ``clear``, as OpenCV's blending of one over the
    other does. The table holds the radii from ``low`` up, drawn as they are first asked for
    (:meth:`ensure`), dots up to ``max_radius_px``.
    """

    def __init__(self, background: int, dot_level: int, cols: int, max_radius_px: float) -> None:
        self.background, self.dot_level = background, dot_level
        self.cols = cols
        self.max_radius_px = float(max_radius_px)
        self.half = sprite_half(max_radius_px)
        self.size = 2 * self.half + 1
        self.low = 0  # the table's first radius (1/16 px)
        self.offsets = np.zeros((0, SCALE * SCALE, 0), dtype=np.int64)  # [radius - low, phase, pixel]
        self.clear = np.zeros((0, SCALE * SCALE, 0), dtype=np.float32)
        self.lengths = np.zeros(0, dtype=np.int64)  # drawn pixels of the largest sprite of each radius
        self._drawn: dict[int, list[tuple[np.ndarray, np.ndarray]]] = {}  # (offsets, values) by radius, phase
        self._reach: dict[int, tuple[int, int]] = {}  # by radius: the lowest and highest row/column offset drawn
        self.reach = np.zeros((0, 2), dtype=np.int64)  # [radius - low]: the same, as the table's rows

    def ensure(self, smallest: int, largest: int) -> None:
        """Have the sprites of every radius from ``smallest`` to ``largest`` (1/16 px, ≥ 1) in the table."""
        if self._drawn and smallest >= self.low and largest < self.low + len(self.offsets):
            return
        if largest / SCALE > self.max_radius_px:
            raise TouchlabError(f"a pin dot of radius {largest / SCALE:.2f} px is larger than the batched renderer "
                                f"draws ({self.max_radius_px:g} px); lower the sensor's dot_radius_mm or image_scale")
        low = min(smallest, self.low) if self._drawn else smallest
        high = max(largest, self.low + len(self.offsets) - 1) if self._drawn else largest
        patch = np.empty((self.size, self.size), dtype=np.uint8)
        rows, cols = np.mgrid[-self.half:self.half + 1, -self.half:self.half + 1]
        flat = (rows * self.cols + cols).ravel()
        base = self.half * SCALE
        for radius in range(low, high + 1):
            if radius in self._drawn:
                continue
            phases = []
            for phase in range(SCALE * SCALE):
                patch[:] = self.background
                cv2.circle(patch, (base + phase % SCALE, base + phase // SCALE), radius, self.dot_level, -1,
                           cv2.LINE_AA, SHIFT)
                changed = np.flatnonzero(patch.ravel() != self.background)
                phases.append((flat[changed], patch.ravel()[changed]))
                reached = np.concatenate([rows.ravel()[changed], cols.ravel()[changed], [0]])
                low_reach, high_reach = self._reach.get(radius, (0, 0))
                self._reach[radius] = (min(low_reach, int(reached.min())), max(high_reach, int(reached.max())))
            self._drawn[radius] = phases
        drawn = [self._drawn[radius] for radius in range(low, high + 1)]
        self.lengths = np.array([max(len(o) for o, _ in phases) for phases in drawn], dtype=np.int64)
        width = max(int(self.lengths.max()), 1)
        self.offsets = np.zeros((len(drawn), SCALE * SCALE, width), dtype=np.int64)
        self.clear = np.ones((len(drawn), SCALE * SCALE, width), dtype=np.float32)
        span = max(self.dot_level - self.background, 1)
        for k, phases in enumerate(drawn):
            for phase, (offsets, values) in enumerate(phases):
                self.offsets[k, phase, :len(offsets)] = offsets
                self.clear[k, phase, :len(values)] = (self.dot_level - values.astype(np.float32)) / span
        self.reach = np.array([self._reach[radius] for radius in range(low, high + 1)], dtype=np.int64)
        self.low = low


@functools.cache
def dot_sprites(background: int, dot_level: int, cols: int, max_radius_px: float) -> DotSprites:
    """The sprites of dots of ``dot_level`` on ``background`` in images ``cols`` wide, shared by every drawer
    (a batch per episode or per tap draws them once per process)."""
    return DotSprites(background, dot_level, cols, max_radius_px)


class BatchDrawer:
    """Draws ``[N, H, W]`` pin images as ``PinCamera.draw`` does one, blur and bank noise included."""

    def __init__(self, camera: PinCamera, rest_radius_px: float = 2.5) -> None:
        """``rest_radius_px``: the largest dot with no contact; dots up to ``DOT_GROWTH`` times it (at least
        ``MIN_DOT_RADIUS`` px) are drawn."""
        self.camera = camera
        self._blur_half = camera.blur_kernel // 2 if camera.blur_px > 0 else 0
        largest = max(MIN_DOT_RADIUS, DOT_GROWTH * float(rest_radius_px))
        self.margin = 2 * self._blur_half  # room for an image's mirrored band and the next one's (no more: blurred area)
        self._canvas = np.empty(0, dtype=np.float32)
        self._mosaics = [np.empty(0, dtype=np.uint8), np.empty(0, dtype=np.uint8)]
        self._works: dict[str, np.ndarray] = {}
        self.sprites = dot_sprites(camera.background, camera.dot_level, camera.image_shape[1] + 2 * self.margin,
                                   largest)
        self._bank = camera.bank
        self._noise_steps: tuple[np.ndarray, np.ndarray] | None = None

    def clean(self, uv: np.ndarray, radius_px: np.ndarray) -> np.ndarray:
        """Blurred noise-free images ``[N, H, W]`` uint8 of dots at ``uv`` ``[N, pins, 2]`` (column, row) with
        radii ``radius_px`` ``[N, pins]`` (pixels), as ``camera.draw(uv[i], radius_px[i], None)``: a view
        into the drawer's buffers, valid until its next call.

        The images are drawn into one canvas, each framed by ``margin`` pixels (shared with the next
        image's: two blur half-widths, so the blurred area stays small); dots the image's border cuts
        are drawn clipped (:meth:`_draw_cut`); before the blur the frame's bands are overwritten by the
        image mirrored (OpenCV's default border), so each image is blurred as on its own.
        """
        count = len(radius_px)
        rows, cols = self.camera.image_shape
        margin, width = self.margin, self.sprites.cols
        pitch = rows + margin
        size = (count * pitch + margin) * width + 1  # the last element is a sink for dots not drawn
        if self._canvas.size < size:
            self._canvas = np.empty(size, dtype=np.float32)
        canvas = self._canvas[:size]
        canvas.fill(1.0)  # the background left showing
        if count:
            centres = np.rint(uv * SCALE).astype(np.int64)
            radii = np.maximum(np.rint(radius_px * SCALE), 1).astype(np.int64)
            smallest, largest = int(radii.min()), int(radii.max())
            sprites = self.sprites
            sprites.ensure(smallest, largest)
            col, row = (centres[..., 0] >> SHIFT) + margin, (centres[..., 1] >> SHIFT) + margin
            sprite = ((radii - sprites.low) * (SCALE * SCALE) + (centres[..., 1] & (SCALE - 1)) * SCALE
                      + (centres[..., 0] & (SCALE - 1))).ravel()
            width_table = sprites.offsets.shape[-1]  # padding pixels: offset 0 (the centre) and clear 1
            index = self._work("index", (len(sprite), width_table), np.int64)
            np.take(sprites.offsets.reshape(-1, width_table), sprite, axis=0, out=index, mode="clip")
            index += ((np.arange(count)[:, None] * pitch + row) * width + col).reshape(-1, 1)
            near, far = sprites.reach[radii - sprites.low, 0], sprites.reach[radii - sprites.low, 1]
            edge = ((np.minimum(row, col) + near < margin) | (row + far >= margin + rows)
                    | (col + far >= margin + cols))
            if edge.any():  # dots the image's border cuts: OpenCV clips them, drawn below as it does
                index[edge.ravel()] = size - 1
            clear = self._work("clear", (len(sprite), width_table), np.float32)
            np.take(sprites.clear.reshape(-1, width_table), sprite, axis=0, out=clear, mode="clip")
            np.multiply.at(canvas, index.ravel(), clear.ravel())
            if edge.any():
                self._draw_cut(canvas[:-1].reshape(-1, width), np.argwhere(edge), centres, radii,
                               self.sprites.half)
        dot, background = self.camera.dot_level, self.camera.background
        mosaic = cv2.convertScaleAbs(canvas[:-1].reshape(count * pitch + margin, width), dst=self._mosaic(0, size - 1),
                                     alpha=-(dot - background), beta=dot)  # dot − (dot − background)·clear
        band = self._blur_half
        framed = mosaic[margin - band:margin - band + count * pitch].reshape(count, pitch, width)
        if self.camera.blur_px > 0 and count:
            for i in range(band):  # OpenCV's BORDER_REFLECT_101 around each image: pixel −1 is pixel 1
                framed[:, band - 1 - i] = framed[:, band + 1 + i]
                framed[:, band + rows + i] = framed[:, band + rows - 2 - i]
            for i in range(band):
                framed[:, :, margin - 1 - i] = framed[:, :, margin + 1 + i]
                framed[:, :, margin + cols + i] = framed[:, :, margin + cols - 2 - i]
            kernel = self.camera.blur_kernel
            mosaic = cv2.GaussianBlur(mosaic, (kernel, kernel), self.camera.blur_px,
                                      dst=self._mosaic(1, size - 1).reshape(mosaic.shape))
            framed = mosaic[margin - band:margin - band + count * pitch].reshape(count, pitch, width)
        return framed[:, band:band + rows, margin:margin + cols]

    def _draw_cut(self, canvas: np.ndarray, dots: np.ndarray, centres: np.ndarray, radii: np.ndarray,
                  reach: int) -> None:
        """Dots (image, pin) that the image border cuts, each drawn by ``cv2.circle`` on a patch ending where the
        image does (so OpenCV clips it there as in the image), multiplied into ``canvas`` as clear."""
        rows, cols = self.camera.image_shape
        margin, pitch = self.margin, rows + self.margin
        background, dot = self.camera.background, self.camera.dot_level
        span = np.float32(max(dot - background, 1))
        for image, pin in dots.tolist():
            x, y = (int(v) for v in centres[image, pin])
            col, row = x >> SHIFT, y >> SHIFT
            x0, x1 = max(col - reach, 0), min(col + reach + 1, cols)
            y0, y1 = max(row - reach, 0), min(row + reach + 1, rows)
            if x0 >= x1 or y0 >= y1:
                continue  # wholly outside the image
            patch = np.full((y1 - y0, x1 - x0), background, dtype=np.uint8)
            cv2.circle(patch, (x - x0 * SCALE, y - y0 * SCALE), int(radii[image, pin]), dot, -1, cv2.LINE_AA, SHIFT)
            top = image * pitch + margin
            canvas[top + y0:top + y1, margin + x0:margin + x1] *= (dot - patch.astype(np.float32)) / span

    def _work(self, name: str, shape: tuple[int, int], dtype: type) -> np.ndarray:
        """A reused work array ``name`` of ``shape`` (fresh memory every call costs page faults)."""
        size = shape[0] * shape[1]
        held = self._works.get(name)
        if held is None or held.size < size:
            held = self._works[name] = np.empty(size, dtype=dtype)
        return held[:size].reshape(shape)

    def _mosaic(self, which: int, size: int) -> np.ndarray:
        """Reused uint8 mosaic ``which`` (0: drawn, 1: blurred) of ``size`` pixels, shaped as the canvas."""
        if self._mosaics[which].size < size:
            self._mosaics[which] = np.empty(size, dtype=np.uint8)
        return self._mosaics[which][:size].reshape(-1, self.sprites.cols)

    def noise_offsets(self, rngs: list[np.random.Generator]) -> np.ndarray:
        """One noise-window start per image, each drawn from its own generator as ``PinCamera.noise`` does."""
        size = self.camera.image_shape[0] * self.camera.image_shape[1]
        return np.array([int(rng.integers(0, NOISE_BANK - size)) for rng in rngs], dtype=np.int64)

    def add_noise(self, images: np.ndarray, offsets: np.ndarray | None) -> np.ndarray:
        """``images`` ``[N, H, W]`` plus the bank's noise window starting at each of ``offsets`` (as
        ``PinCamera.add_noise``, in place); unchanged when ``offsets`` is None or the camera has no noise.

        For a whole grey level g, ⌊g + 0.5 + σ·n⌋ = g + ⌊0.5 + σ·n⌋: the bank is scaled and rounded
        once, split into its rises and falls (uint8), and a frame adds its window's rises and subtracts
        its falls, both saturating (float32 rounding aside, the single sensor's clipped sum).
        """
        if offsets is None or self.camera.noise_std <= 0 or not len(images):
            return images
        count, rows, cols = images.shape
        size = rows * cols
        flat = images.reshape(count, size)
        for steps, apply in zip(self._steps(), (cv2.add, cv2.subtract)):
            apply(flat, np.lib.stride_tricks.sliding_window_view(steps, size)[offsets], dst=flat)
        return images

    def _steps(self) -> tuple[np.ndarray, np.ndarray]:
        """The camera's noise bank in whole grey levels, ⌊0.5 + noise_std·n⌋, as its positive and negative
        parts (uint8, saturated), computed once per drawer."""
        if self._noise_steps is None:
            steps = np.floor(np.float32(self.camera.noise_std) * self._bank + np.float32(0.5))
            self._noise_steps = (np.clip(steps, 0, 255).astype(np.uint8), np.clip(-steps, 0, 255).astype(np.uint8))
        return self._noise_steps
