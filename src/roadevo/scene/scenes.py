"""Colour scenes: which textures cover the road and the ground, the sky, and the noise channel."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

from roadevo.errors import TextureError
from roadevo.scene.sky import Sky, default_sky
from roadevo.scene.texture import DEFAULT_SCENE_CONTRAST, TABLE1, Texture, resolve_texture, scene_texture

CHANNELS = ("red", "green", "blue")


@dataclass(frozen=True, eq=False)  # identity hash: holds arrays, shared by caches
class Scene:
    """The fixed look of a world: road and ground textures, sky, and the channel (0, 1, 2)
    that carries no information and is replaced by noise at the grid level (-1: none)."""

    name: str
    road: Texture
    ground: Texture
    sky: Sky
    noise_channel: int = -1


def colour_scene(number: int, texture_seed: int = 0, contrast: float = DEFAULT_SCENE_CONTRAST) -> Scene:
    """Scene 1, 2 or 3 of Table 1 with H − L = ``contrast``: one object per look, however it
    is asked for (cached: textures are deterministic, and world maps are kept per scene)."""
    return _colour_scene(number, int(texture_seed), float(contrast))


@lru_cache(maxsize=16)
def _colour_scene(number: int, texture_seed: int, contrast: float) -> Scene:
    if number not in TABLE1:
        raise TextureError(f"unknown scene {number!r}: expected 1, 2 or 3")
    noise = TABLE1[number].index("N")
    return Scene(
        f"scene{number}",
        scene_texture(number, "road", texture_seed, contrast),
        scene_texture(number, "ground", texture_seed, contrast),
        default_sky(texture_seed),
        noise,
    )


@lru_cache(maxsize=64)
def texture_scene(road: str, ground: str, texture_seed: int = 0, noise_channel: int = -1) -> Scene:
    """A scene from two named textures or image files (Test II); no noise channel by default."""
    return Scene(
        f"{road}/{ground}",
        resolve_texture(road, "road", texture_seed),
        resolve_texture(ground, "ground", texture_seed),
        default_sky(texture_seed),
        noise_channel,
    )
