"""What the Gymnasium environments draw their episodes from: scenes, a pool of roads, and
the world maps the fast sensor reads, prepared once per (scene, road).

An episode is a (scene, road, start heading, noise seed) drawn from the environment's
seeded generator by :func:`draw_episode`, the one function both the single environment
and the vector environment call, so that the same seed gives the same episode in either.
The roads come from a fixed pool (drawn once from ``road_seed`` like evolution's roads,
or given), because a world map takes milliseconds to build and about 22 MB to hold:
building one per reset would cost more than the steps of an episode.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple, Sequence

import numpy as np

from roadevo.camera.camera import Camera
from roadevo.camera.sensor import PRESETS, FastSensor, build_sensor_maps
from roadevo.config import EnvironmentConfig
from roadevo.scene.road import Road, random_road
from roadevo.scene.scenes import Scene, colour_scene, texture_scene
from roadevo.scene.texture import TABLE1

EVOLUTION_ENVIRONMENTS = EnvironmentConfig()
"""Evolution's defaults (tiles, bend bound, start-heading range, texture seed), which the
environments' roads and start headings follow."""

NOISE_SEED_END = 2**63 - 1
"""Noise seeds are drawn from [0, NOISE_SEED_END)."""

RESET_OPTIONS = ("scene", "road", "heading_deg", "noise_seed")
"""The keys ``reset(options=...)`` accepts (a vector environment also takes ``reset_mask``)."""


def resolve_scenes(scene, textures, texture_seed: int,
                   scene_contrast: float = EVOLUTION_ENVIRONMENTS.scene_contrast) -> tuple[tuple, tuple[Scene, ...]]:
    """(keys, scenes): the colour scenes ``scene`` (a number 1-3, a sequence of them, or None
    for all three; H − L = ``scene_contrast``) or, if ``textures`` is given, the texture scenes
    of its (road, ground) pairs (one pair or a sequence). A key is what ``options["scene"]``
    names a scene by."""
    if textures is not None:
        if scene is not None:
            raise ValueError("give either scene (colour scenes) or textures (texture scenes), not both")
        pairs = [textures] if _is_pair(textures) else list(textures)
        if not pairs or not all(_is_pair(p) for p in pairs):
            raise ValueError(f"textures must be a (road, ground) pair of texture names or a non-empty sequence of pairs, got {textures!r}")
        keys = tuple((str(r), str(g)) for r, g in pairs)
        return keys, tuple(texture_scene(r, g, texture_seed) for r, g in keys)
    numbers = tuple(TABLE1) if scene is None else ((scene,) if isinstance(scene, (int, np.integer)) else tuple(scene))
    if not numbers or not all(isinstance(s, (int, np.integer)) and int(s) in TABLE1 for s in numbers):
        raise ValueError(f"scene must be a colour scene number {tuple(TABLE1)}, a sequence of them, or None (all), got {scene!r}")
    keys = tuple(int(s) for s in numbers)
    return keys, tuple(colour_scene(s, texture_seed, scene_contrast) for s in keys)


def _is_pair(value) -> bool:
    return isinstance(value, (tuple, list)) and len(value) == 2 and all(isinstance(v, str) for v in value)


def resolve_roads(roads, road_seed: int) -> tuple[Road, ...]:
    """The road pool: ``roads`` roads drawn from ``road_seed`` as evolution draws them (its
    tile count and bend bound, first bends alternating left and right), or the given Road(s)."""
    if isinstance(roads, Road):
        return (roads,)
    if isinstance(roads, (int, np.integer)) and not isinstance(roads, bool):
        if roads < 1:
            raise ValueError(f"roads must be >= 1 (the size of the road pool), got {roads}")
        rng = np.random.default_rng(road_seed)
        cfg = EVOLUTION_ENVIRONMENTS
        return tuple(random_road(rng, cfg.tiles, cfg.bound_deg, "left" if k % 2 == 0 else "right",
                                 tile_angles=cfg.tile_angles) for k in range(int(roads)))
    pool = tuple(roads) if isinstance(roads, Sequence) else ()
    if not pool or not all(isinstance(r, Road) for r in pool):
        raise ValueError(f"roads must be a pool size (int >= 1), a Road or a non-empty sequence of Roads, got {roads!r}")
    return pool


@dataclass(frozen=True)
class Episode:
    """What a reset draws: indices into the environment's scenes and road pool, the start
    heading relative to the first tile, and the seed of the noise channel."""

    scene: int
    road: int
    heading_deg: float
    noise_seed: int


def draw_episode(rng: np.random.Generator, scene_keys: tuple, n_roads: int, start_heading_deg: float, options: dict | None) -> Episode:
    """The next episode from ``rng``; ``options`` (see :data:`RESET_OPTIONS`) fix parts of it.

    Every draw is made whatever the options say, so options never shift the stream that
    later episodes come from. ``options["road"]`` is an index into the pool here (a single
    environment also accepts a Road, handled by its caller).
    """
    scene = int(rng.integers(len(scene_keys)))
    road = int(rng.integers(n_roads))
    heading = float(rng.uniform(-start_heading_deg, start_heading_deg))
    noise_seed = int(rng.integers(0, NOISE_SEED_END))
    options = options or {}
    unknown = sorted(set(options) - set(RESET_OPTIONS))
    if unknown:
        raise ValueError(f"unknown reset option(s) {', '.join(map(repr, unknown))}: expected some of {', '.join(RESET_OPTIONS)}")
    if "scene" in options:
        key = tuple(options["scene"]) if isinstance(options["scene"], (tuple, list)) else options["scene"]
        if key not in scene_keys:
            raise ValueError(f"options['scene'] must be one of this environment's scenes {scene_keys}, got {options['scene']!r}")
        scene = scene_keys.index(key)
    if "road" in options and not isinstance(options["road"], Road):
        r = options["road"]
        if not isinstance(r, (int, np.integer)) or not 0 <= r < n_roads:
            raise ValueError(f"options['road'] must be an index into the road pool [0, {n_roads}), got {r!r}")
        road = int(r)
    if "heading_deg" in options:
        heading = float(options["heading_deg"])
        if not math.isfinite(heading):
            raise ValueError(f"options['heading_deg'] must be finite, got {options['heading_deg']!r}")
    if "noise_seed" in options:
        noise_seed = int(options["noise_seed"])
        if not 0 <= noise_seed < 2**64:
            raise ValueError(f"options['noise_seed'] must be in [0, 2**64), got {options['noise_seed']!r}")
    return Episode(scene, road, heading, noise_seed)


class WorldTables(NamedTuple):
    """Per world, what the step kernel reads besides the maps (see :class:`Worlds`)."""

    centres: np.ndarray
    tile_start: np.ndarray
    d_ref: np.ndarray
    noise_channel: np.ndarray


@dataclass(frozen=True, eq=False)
class Worlds:
    """(scene, road) worlds as the step kernel takes them: their sensor (maps, skies, strata)
    and per world its tile centres (``centres[tile_start[w]:tile_start[w + 1]]``), D_r (the
    distance from first to last tile) and noise channel."""

    scenes: tuple[Scene, ...]
    roads: tuple[Road, ...]
    sensor: FastSensor
    centres: np.ndarray
    tile_start: np.ndarray
    d_ref: np.ndarray
    noise_channel: np.ndarray
    tables: WorldTables = field(init=False)
    """The four arrays above as the kernel's bundle."""

    def __post_init__(self):
        object.__setattr__(self, "tables", WorldTables(self.centres, self.tile_start, self.d_ref, self.noise_channel))

    @property
    def n_worlds(self) -> int:
        return len(self.scenes)


def prepare_worlds(pairs: list[tuple[Scene, Road]], camera: Camera = Camera(), sensor_preset: str = "standard") -> Worlds:
    """Build the world maps of every (scene, road) pair (in one parallel call) and their tables."""
    if sensor_preset not in PRESETS:
        raise ValueError(f"unknown sensor_preset {sensor_preset!r}: expected one of {', '.join(PRESETS)}")
    scenes = tuple(s for s, _ in pairs)
    roads = tuple(r for _, r in pairs)
    d_ref = np.array([np.hypot(*(r.centres[-1] - r.centres[0])) for r in roads])
    if np.any(d_ref <= 0):
        raise ValueError("every road's last tile must lie away from its first (D_r > 0)")
    maps = build_sensor_maps(list(pairs), camera, sensor_preset)
    sensor = FastSensor(maps, [s.sky for s in scenes], camera, sensor_preset)
    centres = np.ascontiguousarray(np.concatenate([r.centres for r in roads]))
    tile_start = np.concatenate([[0], np.cumsum([r.n_tiles for r in roads])]).astype(np.int64)
    noise_channel = np.array([s.noise_channel for s in scenes], np.int64)
    return Worlds(scenes, roads, sensor, centres, tile_start, d_ref, noise_channel)
