"""The TacTip's internal camera: pinhole projection of pin tips and drawing them as bright dots.

Image convention: sensor +x is image right (column increasing), sensor +y is image up (row
decreasing); pixel (row i, column j) has its centre at image coordinates (j, i).
"""
from __future__ import annotations

import functools

import cv2
import numpy as np

SHIFT = 4  # cv2.circle fractional bits: centres and radii to 1/16 pixel
SCALE = 1 << SHIFT
NOISE_BANK = 1 << 20  # standard-normal values drawn once; each frame takes a random window
NOISE_BANK_SEED = 20190101
BACKGROUND = 25  # grey level of the dark pad interior
DOT = 235  # grey level of a pin tip


@functools.cache
def noise_bank() -> np.ndarray:
    """The fixed bank of standard-normal values every camera's noise windows come from, drawn once per
    process (read-only, shared), so building a sensor per tap does not redraw a million normals."""
    bank = np.random.default_rng(NOISE_BANK_SEED).standard_normal(NOISE_BANK, dtype=np.float32)
    bank.flags.writeable = False
    return bank


class PinCamera:
    """A pinhole at ``camera_height`` above the pad tip looking down the sensor axis.

    ``focal_px`` is chosen by :meth:`fit` so the undeformed pins fill the image (times ``image_scale``);
    ``rotation`` (rad) turns the pin image in its plane about the image centre (sensor +x towards +y).
    Dots have a physical radius, so they grow as a pin comes closer to the camera; the image's grey
    levels are ``brightness_gain``·level + ``brightness_offset`` of the dark pad and the bright dots.
    """

    def __init__(self, image_shape: tuple[int, int], camera_height: float, dot_radius: float,
                 blur_px: float, noise_std: float, *, brightness_gain: float = 1.0, brightness_offset: float = 0.0,
                 rotation: float = 0.0) -> None:
        self.image_shape = image_shape
        self.camera_height = camera_height
        self.dot_radius = dot_radius
        self.blur_px = blur_px
        self.blur_kernel = 2 * int(np.ceil(2.5 * blur_px)) + 1  # Gaussian cut at 2.5 σ (OpenCV's default is wider, slower)
        self.noise_std = noise_std
        self.background, self.dot_level = (int(np.clip(np.rint(brightness_gain * level + brightness_offset), 0, 255))
                                           for level in (BACKGROUND, DOT))
        self.rotation = float(rotation)
        self.focal_px = 1.0
        self.bank = noise_bank()
        rows, cols = image_shape
        self.centre = np.array([(cols - 1) / 2.0, (rows - 1) / 2.0])

    @classmethod
    def fitted(cls, rest_tips: np.ndarray, image_shape: tuple[int, int], camera_height: float, dot_radius: float,
               blur_px: float, noise_std: float, *, image_scale: float = 1.0,
               **looks: float) -> tuple["PinCamera", np.ndarray, np.ndarray]:
        """A camera whose image the undeformed pins fill (times ``image_scale``), with their pixel positions
        and dot radii; ``looks`` are the constructor's brightness and rotation keywords."""
        camera = cls(image_shape, camera_height, dot_radius, blur_px, noise_std, **looks)
        camera.fit(rest_tips)
        if image_scale != 1.0:
            camera.focal_px *= image_scale
        uv, radius = camera.project(rest_tips)
        return camera, uv, radius

    def fit(self, tips: np.ndarray, fill: float = 0.9) -> None:
        """Set the focal length so the outermost of ``tips`` lands at ``fill`` of the half-image."""
        lateral = np.hypot(tips[:, 0], tips[:, 1]) / (self.camera_height - tips[:, 2])
        self.focal_px = fill * (min(self.image_shape) / 2.0) / float(lateral.max())

    def project(self, tips: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Image coordinates (column, row) of each tip and its dot radius in pixels."""
        scale = self.focal_px / (self.camera_height - tips[:, 2])
        x, y = tips[:, 0], tips[:, 1]
        if self.rotation:
            c, s = np.cos(self.rotation), np.sin(self.rotation)
            x, y = c * x - s * y, s * x + c * y
        uv = np.empty((len(tips), 2))
        uv[:, 0] = self.centre[0] + scale * x
        uv[:, 1] = self.centre[1] - scale * y
        return uv, scale * self.dot_radius

    def draw(self, uv: np.ndarray, radius_px: np.ndarray, rng: np.random.Generator | None) -> np.ndarray:
        """Anti-aliased dots at sub-pixel centres, light blur, Gaussian noise (skipped if ``rng`` is None)."""
        image = np.full(self.image_shape, self.background, dtype=np.uint8)
        centres = np.rint(uv * SCALE).astype(np.int32).tolist()
        radii = np.maximum(np.rint(radius_px * SCALE), 1).astype(np.int32).tolist()
        for centre, radius in zip(centres, radii):
            cv2.circle(image, centre, radius, self.dot_level, -1, cv2.LINE_AA, SHIFT)
        return self.finish(image, rng)

    def noise(self, rng: np.random.Generator) -> np.ndarray:
        """Unit Gaussian noise for one frame: a window of the fixed bank at an offset drawn from ``rng``.

        Drawing 16k normals per frame would cost more than the rest of the sensor model; the
        window offset (from the seeded generator) makes frames and seeds differ all the same.
        """
        size = self.image_shape[0] * self.image_shape[1]
        start = int(rng.integers(0, NOISE_BANK - size))
        return self.bank[start:start + size].reshape(self.image_shape)

    def finish(self, image: np.ndarray, rng: np.random.Generator | None) -> np.ndarray:
        """Blur and add noise to a uint8 image (shared by the pin and the depth outputs)."""
        if self.blur_px > 0:
            image = cv2.GaussianBlur(image, (self.blur_kernel, self.blur_kernel), self.blur_px)
        return self.add_noise(image, rng)

    def add_noise(self, image: np.ndarray, rng: np.random.Generator | None) -> np.ndarray:
        """``image`` plus Gaussian pixel noise (unchanged if ``rng`` is None or noise is off)."""
        if rng is not None and self.noise_std > 0:
            noise = self.noise(rng)
            noisy = cv2.scaleAdd(noise, self.noise_std, image.astype(np.float32) + 0.5)
            image = np.clip(noisy, 0, 255, out=noisy).astype(np.uint8)
        return image
