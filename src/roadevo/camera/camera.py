"""The pinhole camera fixed on the robot, and the per-pixel geometry derived from it.

Robot frame: x forward, y left, z up, origin on the ground under the robot's centre.
Because the camera never moves relative to the robot, where each pixel's ray meets
the ground (or the sky) is computed once per camera, here, in plain NumPy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np


@dataclass(frozen=True)
class Camera:
    """Fixed camera settings (READING.md defaults)."""

    width: int = 250
    """Image width in pixels."""
    height: int = 200
    """Image height in pixels."""
    hfov_deg: float = 60.0
    """Horizontal field of view."""
    pitch_deg: float = 20.0
    """Downward tilt of the optical axis."""
    mount_height_m: float = 0.50
    """Height of the optical centre above the ground."""
    forward_offset_m: float = 0.0
    """Position of the camera ahead of the robot's centre."""
    near_m: float = 0.05
    """Near clipping distance (never reached by the ground at these settings)."""
    far_m: float = 50.0
    """Far clipping distance along the ray: ground beyond it shows the skybox, as in OpenGL."""
    grid: int = 5
    """The image is averaged over a grid × grid array of cells."""

    @property
    def focal_px(self) -> float:
        return (self.width / 2) / math.tan(math.radians(self.hfov_deg) / 2)

    def validate(self) -> None:
        if self.width % self.grid or self.height % self.grid:
            raise ValueError(f"camera {self.width}×{self.height} is not divisible into a {self.grid}×{self.grid} grid")


@dataclass(frozen=True)
class PixelGeometry:
    """Per-pixel ray results in the robot frame, arrays of shape (height, width)."""

    ground_x: np.ndarray
    ground_y: np.ndarray
    is_sky: np.ndarray
    sky_azimuth: np.ndarray
    """Ray azimuth relative to the robot's heading (rad), valid where ``is_sky``."""
    sky_elevation: np.ndarray
    """Ray elevation above the horizontal (rad), valid where ``is_sky``."""


def pixel_rays(camera: Camera, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """Ray directions (..., 3) in the robot frame through pixel positions (row, col), continuous
    coordinates with pixel centres at +0.5."""
    p = math.radians(camera.pitch_deg)
    f = camera.focal_px
    xc = (cols - camera.width / 2) / f  # right
    yc = (rows - camera.height / 2) / f  # down
    forward = np.array([math.cos(p), 0.0, -math.sin(p)])
    up = np.array([math.sin(p), 0.0, math.cos(p)])
    right = np.array([0.0, -1.0, 0.0])
    return forward + xc[..., None] * right - yc[..., None] * up


def intersect_ground(camera: Camera, rays: np.ndarray):
    """(ground_x, ground_y, is_sky) for rays from the optical centre; a ray is sky when it
    points up or meets the ground farther than ``far_m``."""
    dz = rays[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(dz < 0, camera.mount_height_m / -dz, np.inf)
    length = t * np.linalg.norm(rays, axis=-1)
    is_sky = ~(length <= camera.far_m)
    tt = np.where(is_sky, 0.0, t)
    gx = camera.forward_offset_m + tt * rays[..., 0]
    gy = tt * rays[..., 1]
    return gx, gy, is_sky


@lru_cache(maxsize=8)
def pixel_geometry(camera: Camera) -> PixelGeometry:
    """Where the ray through the centre of every pixel goes (cached per camera)."""
    camera.validate()
    rows, cols = np.meshgrid(np.arange(camera.height) + 0.5, np.arange(camera.width) + 0.5, indexing="ij")
    rays = pixel_rays(camera, rows, cols)
    gx, gy, sky = intersect_ground(camera, rays)
    az = np.arctan2(rays[..., 1], rays[..., 0])
    el = np.arctan2(rays[..., 2], np.hypot(rays[..., 0], rays[..., 1]))
    out = PixelGeometry(gx, gy, sky, az, el)
    for a in (out.ground_x, out.ground_y, out.is_sky, out.sky_azimuth, out.sky_elevation):
        a.setflags(write=False)
    return out


def horizon_row(camera: Camera) -> float:
    """Image row (continuous) of the horizon."""
    return camera.height / 2 - camera.focal_px * math.tan(math.radians(camera.pitch_deg))
