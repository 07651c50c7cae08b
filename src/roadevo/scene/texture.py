"""Textures: procedural surfaces, image files, and the road's noisy faded edges.

A :class:`Texture` is an RGBA float32 image in [0, 1] laid over a square of
``size_m`` metres. For a road tile, columns run along the tile's heading (u) and
rows across it (v, to the left); for the ground, columns run along world x and
rows along world y, repeating every ``size_m`` metres.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roadevo.errors import TextureError
from roadevo.scene.road import SPACING_FRACTION

ROAD_TEXELS = 140
"""Road texture resolution (1 cm per texel over a 1.40 m tile)."""
GROUND_TEXELS = 256
"""Ground texture resolution (1 cm per texel over one 2.56 m ground tile)."""
GROUND_TILE_M = 2.56
"""Period of the tiled ground texture."""
FADE_START_M = 0.55
"""Half-width where the road's alpha starts to fall (fully opaque inside)."""
FADE_END_M = 0.65
"""Half-width where the road's alpha reaches zero: a ~10 cm fade, visible width ≈ 1.20 m."""


@dataclass(frozen=True, eq=False)  # identity hash: holds arrays, shared by caches
class Texture:
    """An RGBA image over a square of ``size_m`` metres."""

    rgba: np.ndarray
    size_m: float
    name: str = ""

    def __post_init__(self):
        a = np.ascontiguousarray(self.rgba, dtype=np.float32)
        if a.ndim != 3 or a.shape[2] != 4 or a.shape[0] < 2 or a.shape[1] < 2:
            raise TextureError(f"texture {self.name!r}: expected an (h, w, 4) RGBA array, got {a.shape}")
        object.__setattr__(self, "rgba", a)

    @property
    def rgb_mean(self) -> np.ndarray:
        return self.rgba[..., :3].reshape(-1, 3).mean(axis=0)


# --- procedural noise -----------------------------------------------------------------------


def fractal_noise(rng: np.random.Generator, n: int, beta: float = 1.6, min_period_px: float = 2.0) -> np.ndarray:
    """Periodic (tileable) 1/f^beta noise on an n×n grid, zero mean and unit std."""
    white = rng.standard_normal((n, n))
    fy = np.fft.fftfreq(n)[:, None]
    fx = np.fft.rfftfreq(n)[None, :]
    f = np.hypot(fx, fy)
    f[0, 0] = 1.0
    amp = f ** (-beta / 2.0 - 0.5)
    amp[f > 1.0 / min_period_px] = 0.0
    amp[0, 0] = 0.0
    field = np.fft.irfft2(np.fft.rfft2(white) * amp, s=(n, n))
    field -= field.mean()
    return field / field.std()


def smooth_noise_1d(rng: np.random.Generator, n: int, cycles: int) -> np.ndarray:
    """Periodic smooth noise of length n with at most ``cycles`` oscillations, zero mean, unit std."""
    cycles = min(cycles, (n - 1) // 2)  # short images (a narrow texture file) hold fewer oscillations
    if cycles < 1:
        return np.zeros(n)
    spec = np.zeros(n // 2 + 1, complex)
    k = np.arange(1, cycles + 1)
    spec[k] = (rng.standard_normal(cycles) + 1j * rng.standard_normal(cycles)) / k
    x = np.fft.irfft(spec, n)
    return (x - x.mean()) / x.std()


def fade_alpha(rng: np.random.Generator, n: int = ROAD_TEXELS, size_m: float = 1.40, n_cols: int | None = None) -> np.ndarray:
    """Alpha of a road tile (``n`` rows across the road, ``n_cols`` along it): opaque in the
    middle, falling noisily to zero over ~10 cm at the left and right sides, as if faded by
    hand with a noisy brush."""
    m = n if n_cols is None else n_cols
    v = (np.arange(n) + 0.5) / n * size_m - size_m / 2
    edge_shift = 0.025 * np.stack([smooth_noise_1d(rng, m, 6) for _ in range(2)])  # left, right edge wander
    side = max(n, m)
    grain = 0.35 * fractal_noise(rng, side, beta=1.0)[:n, :m]
    alpha = np.empty((n, m))
    for side, rows in ((0, v >= 0), (1, v < 0)):
        dist = np.abs(v[rows])[:, None] - edge_shift[side][None, :]
        ramp = (FADE_END_M - dist) / (FADE_END_M - FADE_START_M)
        alpha[rows] = ramp + grain[rows] * np.clip(ramp * (1 - ramp) * 4, 0, 1)
    return np.clip(alpha, 0.0, 1.0)


def _from_rgb(rgb: np.ndarray, alpha: np.ndarray | None, size_m: float, name: str) -> Texture:
    a = np.ones(rgb.shape[:2]) if alpha is None else alpha
    return Texture(np.dstack([np.clip(rgb, 0, 1), a]).astype(np.float32), size_m, name)


# --- the colour scenes of Table 1 -----------------------------------------------------------

SCENE_NOISE_MEAN = 0.50
"""Value of the noise channel in the textures (the sensor replaces it with random draws)."""
DEFAULT_SCENE_CONTRAST = 0.60
"""H − L of Table 1, which the paper does not give: H = 0.80 and L = 0.20 about the noise
channel's mean (``environments.scene_contrast``), from roadevo 0.2.0 on. The runs of 0.1.0
used 0.2 (H = 0.60, L = 0.40), as the lab reading file does (``experiments/readings/lab.toml``);
docs/paper-map.md, "Defaults", says why 0.6 replaced it."""
SCENE_TEXTURE_STD = 0.04
"""Standard deviation of the luminance texture added to every channel, on both surfaces."""

# Table 1 of the paper: per scene, the road's value in each channel ('H', 'L' or 'N' = noise).
TABLE1 = {
    1: ("N", "L", "H"),
    2: ("H", "N", "L"),
    3: ("L", "H", "N"),
}


def scene_high_low(contrast: float = DEFAULT_SCENE_CONTRAST) -> tuple[float, float]:
    """H and L of Table 1 for a contrast H − L: symmetric about the noise channel's mean, so
    that an equal-weight grey mix shows the road no contrast in any scene."""
    if not 0.0 <= contrast <= 1.0:
        raise TextureError(f"scene contrast {contrast!r}: expected H - L in [0, 1]")
    return SCENE_NOISE_MEAN + contrast / 2, SCENE_NOISE_MEAN - contrast / 2


def scene_channel_values(scene: int, surface: str, contrast: float = DEFAULT_SCENE_CONTRAST) -> tuple[float, float, float]:
    """Mean R, G, B of the road or ground in a colour scene: road gets Table 1, ground the reverse."""
    if scene not in TABLE1:
        raise TextureError(f"unknown colour scene {scene!r}: expected 1, 2 or 3")
    swap = {"H": "L", "L": "H", "N": "N"}
    codes = TABLE1[scene] if surface == "road" else tuple(swap[c] for c in TABLE1[scene])
    high, low = scene_high_low(contrast)
    value = {"H": high, "L": low, "N": SCENE_NOISE_MEAN}
    return tuple(value[c] for c in codes)


def scene_texture(scene: int, surface: str, seed: int = 0, contrast: float = DEFAULT_SCENE_CONTRAST) -> Texture:
    """Road or ground texture of colour scene 1, 2 or 3 (H − L = ``contrast``); exact-zero-mean
    luminance grain, the same for every contrast."""
    rng = np.random.default_rng([seed, scene, 0 if surface == "road" else 1])
    n = ROAD_TEXELS if surface == "road" else GROUND_TEXELS
    size = 1.40 if surface == "road" else GROUND_TILE_M
    grain = SCENE_TEXTURE_STD * np.clip(fractal_noise(rng, n), -3.5, 3.5)
    if surface == "road":
        alpha = fade_alpha(rng, n, size)
        # Zero mean where the road is seen: opaque, and behind the front strip that the next
        # tile covers (a zero mean over the whole texture left a grey contrast up to 0.011).
        u = (np.arange(n) + 0.5) / n * size - size / 2
        seen = (alpha == 1.0) & (u < SPACING_FRACTION * size - size / 2)[None, :]
        grain -= grain[seen].mean()
    else:
        alpha = None
        grain -= grain.mean()
    rgb = np.asarray(scene_channel_values(scene, surface, contrast))[None, None, :] + grain[..., None]
    return _from_rgb(rgb, alpha, size, f"scene{scene}-{surface}")


# --- the six textures of Test II ------------------------------------------------------------

# name: (mean RGB, luminance std, chroma std, fractal beta, fine-grain std)
PALETTES = {
    "grass": ((0.30, 0.46, 0.17), 0.07, 0.035, 1.2, 0.05),
    "sand": ((0.74, 0.64, 0.47), 0.04, 0.015, 1.8, 0.03),
    "blue-asphalt": ((0.28, 0.33, 0.47), 0.04, 0.015, 1.5, 0.04),
    "asphalt1": ((0.22, 0.22, 0.23), 0.03, 0.006, 1.4, 0.04),
    "asphalt2": ((0.68, 0.62, 0.50), 0.04, 0.010, 1.6, 0.035),  # close to sand, as in the paper
    "asphalt3": ((0.44, 0.43, 0.41), 0.04, 0.008, 1.5, 0.04),
}
TEXTURE_NAMES = tuple(PALETTES)
"""The six named textures of Test II, in the paper's order (Fig. 5: G, S, B, T1, T2, T3)."""
TEXTURE_LABELS = {"grass": "G", "sand": "S", "blue-asphalt": "B", "asphalt1": "T1", "asphalt2": "T2", "asphalt3": "T3"}


def named_texture(name: str, surface: str, seed: int = 0) -> Texture:
    """One of the six Test II textures as road (with faded edges) or ground; deterministic."""
    if name not in PALETTES:
        raise TextureError(f"unknown texture {name!r}: expected one of {', '.join(TEXTURE_NAMES)} or an image file")
    mean, lum_std, chroma_std, beta, fine_std = PALETTES[name]
    rng = np.random.default_rng([seed, TEXTURE_NAMES.index(name), 0 if surface == "road" else 1])
    n = ROAD_TEXELS if surface == "road" else GROUND_TEXELS
    size = 1.40 if surface == "road" else GROUND_TILE_M
    lum = lum_std * fractal_noise(rng, n, beta) + fine_std * fractal_noise(rng, n, 0.2)
    chroma = chroma_std * np.stack([fractal_noise(rng, n, beta + 0.4) for _ in range(3)], axis=-1)
    rgb = np.asarray(mean)[None, None, :] + lum[..., None] + chroma
    alpha = fade_alpha(rng, n, size) if surface == "road" else None
    return _from_rgb(rgb, alpha, size, name)


def image_texture(path: str | Path, surface: str, size_m: float | None = None, seed: int = 0) -> Texture:
    """Any PNG/JPEG as road (the faded-edge alpha is applied on top of its own) or ground."""
    from PIL import Image, UnidentifiedImageError

    p = Path(path)
    try:
        with Image.open(p) as im:
            im = im.convert("RGBA")
            arr = np.asarray(im, dtype=np.float32) / 255.0
    except FileNotFoundError:
        raise TextureError(f"{p}: texture file not found") from None
    except (UnidentifiedImageError, OSError) as e:
        raise TextureError(f"{p}: cannot read as an image texture ({e})") from None
    if arr.shape[0] < 2 or arr.shape[1] < 2:
        raise TextureError(f"{p}: texture image must be at least 2×2 pixels, got {arr.shape[1]}×{arr.shape[0]}")
    # Image row 0 is the top: flip so that rows grow with v / world y.
    arr = arr[::-1]
    size = size_m if size_m is not None else (1.40 if surface == "road" else GROUND_TILE_M)
    if surface == "road":
        rng = np.random.default_rng([seed, 99])
        arr = arr.copy()
        arr[..., 3] *= fade_alpha(rng, arr.shape[0], size, arr.shape[1])
    return Texture(arr, size, p.name)


def resolve_texture(spec: str, surface: str, seed: int = 0) -> Texture:
    """A texture from a name of :data:`TEXTURE_NAMES` or an image file path."""
    if spec in PALETTES:
        return named_texture(spec, surface, seed)
    if Path(spec).suffix.lower() in (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff") or Path(spec).exists():
        return image_texture(spec, surface, seed=seed)
    raise TextureError(f"unknown texture {spec!r}: expected one of {', '.join(TEXTURE_NAMES)} or an image file (PNG/JPEG)")
