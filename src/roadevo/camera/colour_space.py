"""Colour spaces the controller may mix instead of R, G, B (beyond the paper).

The paper mixes the camera's R, G, B means with its α, β, γ, "under the assumption that a
similar process could be used with components of other colour spaces (that better separate
luminance from chrominance)". Each space here is a fixed affine map of a grid cell's mean
(R, G, B) in [0, 1] to three components in [0, 1], c = M·rgb + offset, applied after the noise
channel has replaced its camera channel (the noise is the camera's, the space is the eye's);
α, β, γ then weight the three components.

- ``rgb``: the camera's own channels (the paper).
- ``ycbcr``: ITU-R BT.601 luma and chroma, full range as in JPEG (Y, Cb, Cr; chroma centred
  on 0.5).
- ``opponent``: the opponent-colour axes red–green, yellow–blue (both centred on 0.5) and
  intensity (R + G + B) / 3.

Every channel of a colour scene is noise in one scene; in another space the noise reaches
every component, and a mix keeps it out only where the components' weights on that camera
channel cancel. The perception analysis therefore measures a camera channel's share of the
effective mix Mᵀ·(α, β, γ) (``roadevo.evaluation.perception.camera_channel_shares``).
"""

from __future__ import annotations

import numpy as np

COLOUR_SPACES: dict[str, tuple[tuple[tuple[float, float, float], ...], tuple[float, float, float]]] = {
    "rgb": (((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)), (0.0, 0.0, 0.0)),
    "ycbcr": (((0.299, 0.587, 0.114), (-0.168736, -0.331264, 0.5), (0.5, -0.418688, -0.081312)), (0.0, 0.5, 0.5)),
    "opponent": (((0.5, -0.5, 0.0), (0.25, 0.25, -0.5), (1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0)), (0.5, 0.5, 0.0)),
}
"""name: (M, offset) with components = M · (R, G, B) + offset, rows in component order."""
COMPONENT_NAMES = {"rgb": ("R", "G", "B"), "ycbcr": ("Y", "Cb", "Cr"), "opponent": ("RG", "YB", "I")}
"""The three components of each space, in the order α, β, γ weight them."""
CAMERA_COLOUR_SPACE = "rgb"
"""The camera's own channels: the one space whose components need no transform, and in which
α, β, γ weight the camera channels themselves (every other space is a mix of them)."""
DEFAULT_COLOUR_SPACE = CAMERA_COLOUR_SPACE
"""The paper's: the controller mixes the camera's R, G, B (``trial.colour_space``)."""


def colour_space_map(name: str) -> tuple[np.ndarray, np.ndarray]:
    """(M (3, 3), offset (3,)) of a colour space; ValueError naming the spaces for an unknown one."""
    if name not in COLOUR_SPACES:
        raise ValueError(f"unknown colour space {name!r}: expected one of {', '.join(COLOUR_SPACES)}")
    matrix, offset = COLOUR_SPACES[name]
    return np.array(matrix, dtype=np.float64), np.array(offset, dtype=np.float64)


def to_components(rgb: np.ndarray, name: str) -> np.ndarray:
    """The components (..., 3) of RGB values (..., 3) in the space ``name`` (the NumPy twin of
    the engine's transform)."""
    matrix, offset = colour_space_map(name)
    return np.asarray(rgb, dtype=np.float64) @ matrix.T + offset
