"""A simulated GelSight/DIGIT-style RGB tactile sensor: the gel's indentation shaded by coloured lights.

Optical model: the Phong reflection model with three coloured directional lights (red, green and
blue LEDs at three azimuths, grazing the gel) and an ambient term, applied to the normals of the
deformed gel and added to a background image as the difference from the undeformed gel — the
rendering TACTO uses for DIGIT and OmniTact (S. Wang, M. Lambeta, P.-W. Chou, R. Calandra, "TACTO:
A Fast, Flexible, and Open-Source Simulator for High-Resolution Vision-Based Tactile Sensors",
IEEE Robotics and Automation Letters 7(2), 2022), here on a depth map instead of a rendered mesh.

Each frame: ``touchlab.sensor.contact.PadContact`` gives the object's penetration into the domed
gel under the pose (the same contact geometry ``tactip_sim`` uses); the elastomer smooths it
(Gaussian, ``gel_sigma_mm``); its gradient gives the surface normal n ∝ (∂h/∂x, ∂h/∂y, 1) in the
sensor frame; each pixel is ``background + Σ_k colour_k · (kd·max(n·l_k, 0) + ks·max(r_k·v, 0)^α)``
minus the same for the flat gel. With ``markers`` a grid of dark dots is drawn, each moved against
the indentation's slope (the gel pushed aside), and reported as ``reference_pins``/``last_pins``.

Image conventions are those of ``tactip_sim``: the image shows the pad's bounding square, sensor
+x to the right and +y up; frames are ``[H, W, 3]`` uint8 RGB.
"""
from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from touchlab.errors import TouchlabError
from touchlab.sensor.base import SensorBackend
from touchlab.sensor.contact import PadContact
from touchlab.validate import check_number
from touchlab.world import World

MM = 1e-3
SHADE_GAIN = 255.0  # grey levels per unit of shading difference


class GelSightSim(SensorBackend):
    """Simulated RGB gel sensor; constructor keys are those of ``conf/sensor/gelsight_sim.yaml``."""

    needs_world = True

    def __init__(
        self,
        world: World,
        name: str = "gelsight_sim",
        pad_radius_mm: float = 14.0,
        gel_sag_mm: float = 4.0,
        gel_sigma_mm: float = 0.8,
        sample_spacing_mm: float = 0.25,
        height_source: str = "raster",
        image_size: Sequence[int] = (128, 128),
        light_elevation_deg: float = 30.0,
        light_azimuth_deg: Sequence[float] = (90.0, 210.0, 330.0),
        ambient: float = 0.35,
        diffuse: float = 0.6,
        specular: float = 0.2,
        shininess: float = 12.0,
        markers: bool = False,
        marker_spacing_mm: float = 2.5,
        marker_radius_mm: float = 0.35,
        marker_stretch: float = 2.0,
        noise_std: float = 2.0,
        seed: int = 0,
    ) -> None:
        self.name = name
        self.world = world
        key = f"sensor={name}: "
        radius = check_number(f"{key}pad_radius_mm", pad_radius_mm, 0, 200, open_lo=True) * MM
        sag = check_number(f"{key}gel_sag_mm", gel_sag_mm, 0, pad_radius_mm, open_lo=True) * MM
        self.gel_sigma = check_number(f"{key}gel_sigma_mm", gel_sigma_mm, 0, pad_radius_mm) * MM
        spacing = check_number(f"{key}sample_spacing_mm", sample_spacing_mm, 0, pad_radius_mm / 4, open_lo=True) * MM
        if len(image_size) != 2:
            raise TouchlabError(f"{key}image_size={list(image_size)!r} must be [height, width]")
        self._shape = tuple(int(check_number(f"{key}image_size", s, 8, 4096, integer=True)) for s in image_size)
        elevation = np.radians(check_number(f"{key}light_elevation_deg", light_elevation_deg, 0, 90, open_lo=True))
        azimuths = np.radians(np.asarray([float(a) for a in light_azimuth_deg]))
        if azimuths.shape != (3,):
            raise TouchlabError(f"{key}light_azimuth_deg={list(light_azimuth_deg)!r} must list three angles "
                                "(red, green, blue)")
        self.ambient = check_number(f"{key}ambient", ambient, 0, 1)
        self.diffuse = check_number(f"{key}diffuse", diffuse, 0, 10)
        self.specular = check_number(f"{key}specular", specular, 0, 10)
        self.shininess = check_number(f"{key}shininess", shininess, 1, 1000)
        self.noise_std = check_number(f"{key}noise_std", noise_std, 0, 100)
        self.marker_stretch = check_number(f"{key}marker_stretch", marker_stretch, 0, 100)
        surface_radius = (radius**2 + sag**2) / (2 * sag)  # the sphere through the tip and the rim
        self.contact = PadContact(world, radius, spacing, height_source, surface_radius=surface_radius)
        self.pad_radius = radius
        # light directions l_k (sensor frame, unit) and the Phong half-way term's view direction v = ẑ
        self._lights = np.stack([np.cos(elevation) * np.cos(azimuths), np.cos(elevation) * np.sin(azimuths),
                                 np.full(3, np.sin(elevation))], axis=1).astype(np.float32)
        self.pixel = 2 * radius / np.array(self._shape[::-1], dtype=float)  # (x, y) pixel size (m)
        self.background = self._background()
        self._flat_shade = self._shade(np.zeros((1, 1, 3), np.float32) + np.array([0, 0, 1], np.float32))
        self._rng = np.random.default_rng(seed)
        self.last_indentation = np.zeros(len(self.contact), dtype=np.float32)
        if markers:
            spacing_px = check_number(f"{key}marker_spacing_mm", marker_spacing_mm, 0.2, pad_radius_mm,
                                      open_lo=True) * MM / self.pixel[0]
            self.marker_radius = check_number(f"{key}marker_radius_mm", marker_radius_mm, 0, pad_radius_mm / 4,
                                              open_lo=True) * MM / self.pixel[0]
            self.reference_pins = _marker_grid(self._shape, spacing_px)
            self.last_pins = self.reference_pins.copy()
            self.reference_dot_radii = np.full(len(self.reference_pins), self.marker_radius)

    @property
    def image_shape(self) -> tuple[int, int]:
        return self._shape

    @property
    def channels(self) -> int:
        return 3

    def reset(self, seed: int | None = None) -> None:
        """Reseed the noise (the gel keeps no contact history)."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)

    def _background(self) -> np.ndarray:
        """The undeformed gel's image (float RGB, 0..255): ambient light with the LEDs' falloff over the
        gel, each light brighter on its own side, as a real sensor's background frame is."""
        rows, cols = self._shape
        v, u = np.mgrid[0:rows, 0:cols].astype(np.float32)
        x = (u + 0.5) / cols * 2 - 1
        y = 1 - (v + 0.5) / rows * 2
        image = np.empty((rows, cols, 3), np.float32)
        for k in range(3):
            toward = x * self._lights[k, 0] + y * self._lights[k, 1]  # > 0 on the light's side
            image[..., k] = self.ambient * (1.0 + 0.25 * toward / np.cos(np.arcsin(self._lights[k, 2])))
        image *= (1.0 - 0.15 * (x**2 + y**2))[..., None]  # vignetting
        return image * SHADE_GAIN

    def _shade(self, normals: np.ndarray) -> np.ndarray:
        """Phong shading (float RGB, 0..1 per light) of unit ``normals [..., 3]`` under the three lights."""
        n_dot_l = normals @ self._lights.T  # [..., 3]: one column per light, which lights its colour channel
        lit = np.maximum(n_dot_l, 0.0)
        reflect_z = 2.0 * n_dot_l * normals[..., 2:3] - self._lights[:, 2]  # r·v with v = ẑ
        glare = np.maximum(reflect_z, 0.0) ** np.float32(self.shininess)
        glare[n_dot_l <= 0] = 0.0
        return np.float32(self.diffuse) * lit + np.float32(self.specular) * glare

    def gel_depth(self, h: np.ndarray) -> np.ndarray:
        """The gel's indentation (m) at each image pixel from the samples ``h``: smoothed, resized."""
        grid = self.contact.depth_grid(h)
        if self.gel_sigma > 0:
            grid = cv2.GaussianBlur(grid, (0, 0), self.gel_sigma / self.contact.cell, borderType=cv2.BORDER_CONSTANT)
        rows, cols = self._shape
        return cv2.resize(grid, (cols, rows), interpolation=cv2.INTER_LINEAR)

    def read(self) -> np.ndarray:
        """The RGB frame at the world's current sensor pose, ``[H, W, 3]`` uint8."""
        h = self.contact.indentation(self.world.sensor_pose)
        self.last_indentation = h
        depth = self.gel_depth(h) if h.any() else None
        image = self.background.copy()
        if depth is not None:
            # slopes in the sensor frame: +x = image right, +y = image up (row decreasing)
            slope_x = cv2.Sobel(depth, cv2.CV_32F, 1, 0, ksize=3, scale=1 / 8) / np.float32(self.pixel[0])
            slope_y = -cv2.Sobel(depth, cv2.CV_32F, 0, 1, ksize=3, scale=1 / 8) / np.float32(self.pixel[1])
            normals = np.stack([slope_x, slope_y, np.ones_like(depth)], axis=-1)
            normals *= (1.0 / np.sqrt(slope_x * slope_x + slope_y * slope_y + 1.0))[..., None]
            image += SHADE_GAIN * (self._shade(normals) - self._flat_shade)
            if self.reference_pins is not None:
                self.last_pins = self._moved_markers(slope_x, slope_y)
        elif self.reference_pins is not None:
            self.last_pins = self.reference_pins.copy()
        if self.reference_pins is not None:
            image = self._draw_markers(image, self.last_pins)
        if self.noise_std > 0:
            image += np.float32(self.noise_std) * self._rng.standard_normal(image.shape, dtype=np.float32)
        return np.clip(image + 0.5, 0, 255).astype(np.uint8)

    def reference_image(self) -> np.ndarray:
        """The noise-free frame with no contact."""
        image = self.background if self.reference_pins is None else self._draw_markers(self.background,
                                                                                        self.reference_pins)
        return np.clip(image + 0.5, 0, 255).astype(np.uint8)

    def _moved_markers(self, slope_x: np.ndarray, slope_y: np.ndarray) -> np.ndarray:
        """Marker pixels pushed down the indentation's slope by ``marker_stretch`` · slope · pixels per mm."""
        cols, rows = self.reference_pins[:, 0], self.reference_pins[:, 1]
        r = np.clip(np.round(rows).astype(int), 0, self._shape[0] - 1)
        c = np.clip(np.round(cols).astype(int), 0, self._shape[1] - 1)
        reach = self.marker_stretch * MM / self.pixel[0]
        moved = self.reference_pins.copy()
        moved[:, 0] -= reach * slope_x[r, c]
        moved[:, 1] += reach * slope_y[r, c]
        return moved

    def _draw_markers(self, image: np.ndarray, pins: np.ndarray) -> np.ndarray:
        """Dark dots (anti-aliased, sub-pixel) at ``pins`` on a copy of ``image``."""
        mask = np.zeros(self._shape, np.uint8)
        shift = 4
        for x, y in np.round(pins * (1 << shift)).astype(int):
            cv2.circle(mask, (int(x), int(y)), max(1, int(round(self.marker_radius * (1 << shift)))), 255, -1,
                       cv2.LINE_AA, shift)
        return image * (1.0 - 0.8 * mask[..., None].astype(np.float32) / 255.0)


def _marker_grid(shape: tuple[int, int], spacing_px: float) -> np.ndarray:
    """(column, row) pixels of a square grid of dots ``spacing_px`` apart, centred, inside the image."""
    rows, cols = shape
    xs = np.arange(spacing_px / 2 + (cols % spacing_px) / 2, cols, spacing_px)
    ys = np.arange(spacing_px / 2 + (rows % spacing_px) / 2, rows, spacing_px)
    gx, gy = np.meshgrid(xs, ys)
    return np.column_stack([gx.ravel(), gy.ravel()])
