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
MAX_DOT_RADIUS = 6.0  # pixels: the largest dot drawn (a pin tip pressed far towards the camera)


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
    other does. Radii are drawn as they are first asked for (:meth:`ensure`), so the table covers the radii seen so far.
    """

    def __init__(self, background: int, dot_level: int, cols: int) -> None:
        self.background, self.dot_level = background, dot_level
        self.cols = cols
        self.half = sprite_half(MAX_DOT_RADIUS)
        self.size = 2 * self.half + 1
        self.offsets = np.zeros((0, SCALE * SCALE, 0), dtype=np.int64)  # [radius, phase, pixel]
        self.clear = np.zeros((0, SCALE * SCALE, 0), dtype=np.float32)
        self.lengths = np.zeros(0, dtype=np.int64)  # drawn pixels of the largest sprite of each radius
        self._drawn: list[list[tuple[np.ndarray, np.ndarray]]] = []  # (offsets, values) by radius and phase

    def ensure(self, max_radius_q: int) -> None:
        """Draw the sprites of every radius up to ``max_radius_q`` (1/16 px) not drawn yet."""
        have = len(self.offsets)
        if max_radius_q < have:
            return
        if max_radius_q / SCALE + SPRITE_MARGIN > self.half:
            raise TouchlabError(f"a pin dot of radius {max_radius_q / SCALE:.2f} px is larger than the batched "
                                f"renderer draws ({MAX_DOT_RADIUS:g} px); lower the sensor's dot_radius_mm or image_scale")
        patch = np.empty((self.size, self.size), dtype=np.uint8)
        rows, cols = np.mgrid[-self.half:self.half + 1, -self.half:self.half + 1]
        flat = (rows * self.cols + cols).ravel()
        drawn = self._drawn
        base = self.half * SCALE
        for radius in range(len(drawn), max_radius_q + 1):
            phases = []
            for phase in range(SCALE * SCALE):
                patch[:] = self.background
                if radius:
                    cv2.circle(patch, (base + phase % SCALE, base + phase // SCALE), radius, self.dot_level, -1,
                               cv2.LINE_AA, SHIFT)
                changed = np.flatnonzero(patch.ravel() != self.background)
                phases.append((flat[changed], patch.ravel()[changed]))
            drawn.append(phases)
        self.lengths = np.array([max(len(o) for o, _ in phases) for phases in drawn], dtype=np.int64)
        width = int(self.lengths.max())
        self.offsets = np.zeros((len(drawn), SCALE * SCALE, width), dtype=np.int64)
        self.clear = np.ones((len(drawn), SCALE * SCALE, width), dtype=np.float32)
        span = max(self.dot_level - self.background, 1)
        for radius, phases in enumerate(drawn):
            for phase, (offsets, values) in enumerate(phases):
                self.offsets[radius, phase, :len(offsets)] = offsets
                self.clear[radius, phase, :len(values)] = (self.dot_level - values.astype(np.float32)) / span
        self.reach = [int(np.ceil(r / SCALE)) + SPRITE_MARGIN for r in range(len(drawn))]


@functools.cache
def dot_sprites(background: int, dot_level: int, cols: int) -> DotSprites:
    """The sprites of dots of ``dot_level`` on ``background`` in images ``cols`` wide, shared by every drawer
    (a batch per episode or per tap draws them once per process)."""
    return DotSprites(background, dot_level, cols)


class BatchDrawer:
    """Draws ``[N, H, W]`` pin images as ``PinCamera.draw`` does one, blur and bank noise included."""

    def __init__(self, camera: PinCamera) -> None:
        self.camera = camera
        self._blur_half = camera._blur_kernel // 2 if camera.blur_px > 0 else 0
        self.margin = max(sprite_half(MAX_DOT_RADIUS), 2 * self._blur_half)
        self._canvas = np.empty(0, dtype=np.float32)
        self.sprites = dot_sprites(camera.background, camera.dot_level, camera.image_shape[1] + 2 * self.margin)
        self._bank = camera._bank
        self._noise_steps: tuple[np.ndarray, np.ndarray] | None = None

    def clean(self, uv: np.ndarray, radius_px: np.ndarray) -> np.ndarray:
        """Blurred noise-free images ``[N, H, W]`` uint8 of dots at ``uv`` ``[N, pins, 2]`` (column, row) with
        radii ``radius_px`` ``[N, pins]`` (pixels), as ``camera.draw(uv[i], radius_px[i], None)``.

        The images are drawn into one canvas, each framed by ``margin`` pixels (shared with the next
        image's), so a dot reaching past an image's border needs no clipping; before the blur the
        frame's inner band is overwritten by the image mirrored (OpenCV's default border), so each
        image is blurred as on its own.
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
            largest = int(radii.max())
            sprites = self.sprites
            sprites.ensure(largest)
            length = int(sprites.lengths[:largest + 1].max())
            col, row = (centres[..., 0] >> SHIFT) + margin, (centres[..., 1] >> SHIFT) + margin
            phase = (centres[..., 1] & (SCALE - 1)) * SCALE + (centres[..., 0] & (SCALE - 1))
            index = sprites.offsets[radii, phase, :length]
            index += ((np.arange(count)[:, None] * pitch + row) * width + col)[..., None]
            reach = sprites.reach[largest]
            if min(row.min(), col.min()) < reach or row.max() + reach >= pitch or col.max() + reach >= width:
                far = (row < reach) | (row + reach >= pitch + margin) | (col < reach) | (col + reach >= width)
                index[far] = size - 1  # a dot beyond the frame around its image is not drawn
            np.multiply.at(canvas, index.ravel(), sprites.clear[radii, phase, :length].ravel())
        dot, background = self.camera.dot_level, self.camera.background
        mosaic = cv2.convertScaleAbs(canvas[:-1].reshape(count * pitch + margin, width),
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
            kernel = self.camera._blur_kernel
            mosaic = cv2.GaussianBlur(mosaic, (kernel, kernel), self.camera.blur_px)
            framed = mosaic[margin - band:margin - band + count * pitch].reshape(count, pitch, width)
        return framed[:, band:band + rows, margin:margin + cols]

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
        rises, falls = self._steps()
        for i, start in enumerate(offsets.tolist()):
            cv2.add(flat[i], rises[start:start + size], dst=flat[i])
            cv2.subtract(flat[i], falls[start:start + size], dst=flat[i])
        return images

    def _steps(self) -> tuple[np.ndarray, np.ndarray]:
        """The camera's noise bank in whole grey levels, ⌊0.5 + noise_std·n⌋, as its positive and negative
        parts (uint8, saturated), computed once per drawer."""
        if self._noise_steps is None:
            steps = np.floor(np.float32(self.camera.noise_std) * self._bank + np.float32(0.5))
            self._noise_steps = (np.clip(steps, 0, 255).astype(np.uint8), np.clip(-steps, 0, 255).astype(np.uint8))
        return self._noise_steps
