"""The skybox: a world-fixed panorama seen above the horizon (and past the far plane).

It is stored as an equirectangular image (columns = azimuth over 360°, rows =
elevation from -10° to 90°) so that both the reference renderer and the fast
sensor sample the very same function of direction.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from roadevo.scene.texture import fractal_noise, smooth_noise_1d

SKY_AZIMUTH_TEXELS = 720
SKY_ELEVATION_TEXELS = 100
SKY_MIN_ELEVATION_DEG = -10.0


@dataclass(frozen=True, eq=False)  # identity hash: holds arrays, shared by caches
class Sky:
    """Equirectangular RGB panorama: ``rgb[row, col]``, row 0 at -10° elevation, col 0 at azimuth 0."""

    rgb: np.ndarray
    min_elevation_deg: float = SKY_MIN_ELEVATION_DEG

    def __post_init__(self):
        object.__setattr__(self, "rgb", np.ascontiguousarray(self.rgb, dtype=np.float32))


@lru_cache(maxsize=8)
def default_sky(seed: int = 0) -> Sky:
    """Pale at the horizon, blue at the zenith, soft clouds and a faint distant skyline so
    that turning changes what the top rows see. Cached: one object per seed, so that the
    sensor's per-sky tables (keyed by object) are computed once."""
    rng = np.random.default_rng([seed, 7])
    el = SKY_MIN_ELEVATION_DEG + (np.arange(SKY_ELEVATION_TEXELS) + 0.5) / SKY_ELEVATION_TEXELS * (90 - SKY_MIN_ELEVATION_DEG)
    t = np.clip(el / 60.0, 0.0, 1.0)[:, None, None]
    horizon = np.array([0.82, 0.86, 0.90])
    zenith = np.array([0.30, 0.50, 0.82])
    rgb = (1 - t) * horizon + t * zenith
    rgb = np.broadcast_to(rgb, (SKY_ELEVATION_TEXELS, SKY_AZIMUTH_TEXELS, 3)).copy()
    clouds = fractal_noise(rng, SKY_AZIMUTH_TEXELS, beta=2.2)[:SKY_ELEVATION_TEXELS]
    cover = np.clip(clouds - 0.3, 0, None)[..., None] * 0.18 * (el > 2)[:, None, None]
    rgb = rgb + cover * (np.array([0.97, 0.97, 0.98]) - rgb)
    skyline = 1.5 + 1.2 * smooth_noise_1d(rng, SKY_AZIMUTH_TEXELS, 12)  # degrees above the horizon
    below = el[:, None] < skyline[None, :]
    rgb[below] = rgb[below] * 0.55 + 0.45 * np.array([0.42, 0.48, 0.44])
    return Sky(np.clip(rgb, 0, 1))
