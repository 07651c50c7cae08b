"""Road geometry: pure, seeded functions returning tile centres and headings.

A road is a sequence of square tiles. Coordinates are metres in the world frame,
x forward at heading 0, y to the left, headings counter-clockwise. Nothing here
draws anything; rendering lives in :mod:`roadevo.camera`.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roadevo.errors import RoadFileError

TILE_SIZE_M = 1.40
"""Side of a square road tile (paper: 140 cm)."""
SPACING_FRACTION = 0.75
"""Each tile is placed this many tile sizes ahead of the previous one (paper)."""
ON_ROAD_RADIUS_M = 0.60
"""Radius of the circle approximating each tile in the on-road check (paper: 60 cm)."""
TILE_ANGLE_READINGS = ("cumulative", "absolute")
"""Readings of a random road's per-tile angle ("a random angle is then chosen between two bounds
... the new tile is then placed at this position and rotated by the angle"): 'cumulative', each
tile turned by its draw from the last tile's heading (READING.md; the "total angle" the paper
stores), or 'absolute', each tile's heading the draw itself, off the first tile's 0° (a road
that wanders about a straight line, as "pointing up to 20° from the centre line" reads)."""
DEFAULT_TILE_ANGLES = TILE_ANGLE_READINGS[0]
"""READING.md's reading, the package default (``environments.tile_angles``)."""
GOAL_TILES_FROM_END = 2
"""A road's goal is its penultimate tile, index ``n_tiles - 2``: reaching it is a
post-evaluation trial's success and ends the trial (the paper's "penultimate tile")."""


@dataclass(frozen=True)
class Road:
    """A road: tile centres ``(n, 2)`` and headings ``(n,)`` in radians."""

    centres: np.ndarray
    headings: np.ndarray
    tile_size: float = TILE_SIZE_M

    def __post_init__(self):
        c = np.ascontiguousarray(self.centres, dtype=np.float64)
        h = np.ascontiguousarray(self.headings, dtype=np.float64)
        if c.ndim != 2 or c.shape[1] != 2 or h.shape != (c.shape[0],) or c.shape[0] < 2:
            raise ValueError(f"a road needs >= 2 tiles with centres (n, 2) and headings (n,), got {c.shape}, {h.shape}")
        object.__setattr__(self, "centres", c)
        object.__setattr__(self, "headings", h)

    @property
    def n_tiles(self) -> int:
        return int(self.centres.shape[0])

    @property
    def penultimate_tile(self) -> int:
        """The goal tile's index (:data:`GOAL_TILES_FROM_END`): reaching it is post-evaluation's success."""
        return self.n_tiles - GOAL_TILES_FROM_END

    def length(self) -> float:
        """Length of the polyline through the tile centres, in metres."""
        return float(np.sum(np.hypot(*np.diff(self.centres, axis=0).T)))


def _chain(deltas: np.ndarray, tile_size: float, spacing: float) -> Road:
    """Tile 0 at the origin with heading 0; tile k turned by ``deltas[k-1]`` and moved ahead along it."""
    return _along(np.concatenate([[0.0], np.cumsum(deltas)]), tile_size, spacing)


def _along(headings: np.ndarray, tile_size: float, spacing: float) -> Road:
    """Tile 0 at the origin; tile k placed ahead of tile k-1 along ``headings[k]`` and rotated by it."""
    step = spacing * tile_size
    moves = step * np.stack([np.cos(headings[1:]), np.sin(headings[1:])], axis=1)
    centres = np.concatenate([np.zeros((1, 2)), np.cumsum(moves, axis=0)])
    return Road(centres, headings, tile_size)


def random_road(
    rng: np.random.Generator,
    n_tiles: int = 20,
    bound_deg: float = 20.0,
    first: str | None = None,
    tile_size: float = TILE_SIZE_M,
    spacing: float = SPACING_FRACTION,
    *,
    tile_angles: str = DEFAULT_TILE_ANGLES,
) -> Road:
    """The paper's generator: an angle drawn from U(-bound, +bound) per tile after the first,
    read as ``tile_angles`` says (:data:`TILE_ANGLE_READINGS`): by default the heading changes
    by it, cumulatively; ``'absolute'`` makes it the tile's heading. Both readings draw the same
    numbers from ``rng``.

    ``first='left'`` forces the first bend counter-clockwise (positive), ``'right'``
    clockwise; ``None`` leaves its sign random.
    """
    if n_tiles < 2:
        raise ValueError(f"n_tiles must be >= 2, got {n_tiles}")
    if tile_angles not in TILE_ANGLE_READINGS:
        raise ValueError(f"tile_angles must be one of {TILE_ANGLE_READINGS}, got {tile_angles!r}")
    bound = math.radians(bound_deg)
    draws = rng.uniform(-bound, bound, size=n_tiles - 1)
    if first is not None:
        draws[0] = _signed_first(first) * abs(draws[0])
    if tile_angles == "absolute":
        return _along(np.concatenate([[0.0], draws]), tile_size, spacing)
    return _chain(draws, tile_size, spacing)


def bend_road(
    angle_deg: float,
    n_tiles: int = 28,
    first: str = "left",
    reverse_at_deg: float = 110.0,
    tile_size: float = TILE_SIZE_M,
    spacing: float = SPACING_FRACTION,
) -> Road:
    """A smooth bend: every tile turns by the same angle; the direction reverses each time the
    turn accumulated since the last reversal reaches ``reverse_at_deg`` (paper: 110°)."""
    if n_tiles < 2:
        raise ValueError(f"n_tiles must be >= 2, got {n_tiles}")
    sign = _signed_first(first)
    deltas = np.empty(n_tiles - 1)
    corner = 0.0
    for k in range(n_tiles - 1):
        deltas[k] = sign * math.radians(angle_deg)
        corner += abs(angle_deg)
        if corner >= reverse_at_deg - 1e-9:
            sign, corner = -sign, 0.0
    return _chain(deltas, tile_size, spacing)


def straight_road(n_tiles: int = 28, tile_size: float = TILE_SIZE_M, spacing: float = SPACING_FRACTION) -> Road:
    """A straight road along +x."""
    return _chain(np.zeros(n_tiles - 1), tile_size, spacing)


def _signed_first(first: str) -> float:
    if first == "left":
        return 1.0
    if first == "right":
        return -1.0
    raise ValueError(f"first bend must be 'left' or 'right', got {first!r}")


# --- the on-road test -------------------------------------------------------------------------


def on_road(road: Road, x: float, y: float, radius: float = ON_ROAD_RADIUS_M) -> bool:
    """True when the point lies within ``radius`` of some tile centre (the paper's circles)."""
    d2 = np.sum((road.centres - np.array([x, y])) ** 2, axis=1)
    return bool(np.any(d2 <= radius * radius))


def tile_at(road: Road, x: float, y: float, radius: float = ON_ROAD_RADIUS_M) -> int:
    """Highest index of a tile whose circle contains the point, or -1 when off the road."""
    d2 = np.sum((road.centres - np.array([x, y])) ** 2, axis=1)
    inside = np.flatnonzero(d2 <= radius * radius)
    return int(inside[-1]) if inside.size else -1


# --- files ------------------------------------------------------------------------------------


def road_to_dict(road: Road) -> dict:
    return {
        "tile_size": float(road.tile_size),
        "tiles": [
            {"x": float(x), "y": float(y), "heading_deg": float(math.degrees(h))}
            for (x, y), h in zip(road.centres, road.headings)
        ],
    }


def save_road(road: Road, path: str | Path) -> None:
    """Write ``{"tile_size": s, "tiles": [{"x", "y", "heading_deg"}, ...]}``."""
    Path(path).write_text(json.dumps(road_to_dict(road), indent=1) + "\n")


def road_from_dict(data, source: str = "<road>") -> Road:
    """Validate and build a road from the documented JSON structure (extra keys allowed)."""
    if not isinstance(data, dict):
        raise RoadFileError(f"{source}: expected a JSON object with 'tile_size' and 'tiles', got {type(data).__name__}")
    tile_size = data.get("tile_size", TILE_SIZE_M)
    if not isinstance(tile_size, (int, float)) or isinstance(tile_size, bool) or not (0 < tile_size < 100):
        raise RoadFileError(f"{source}: 'tile_size' must be a number of metres in (0, 100), got {tile_size!r}")
    tiles = data.get("tiles")
    if not isinstance(tiles, list) or len(tiles) < 2:
        raise RoadFileError(f"{source}: 'tiles' must be a list of at least 2 tiles, got {tiles!r:.80}")
    xs, ys, hs = [], [], []
    for i, t in enumerate(tiles):
        if not isinstance(t, dict):
            raise RoadFileError(f"{source}: tiles[{i}] must be an object with x, y, heading_deg")
        for key, out in (("x", xs), ("y", ys), ("heading_deg", hs)):
            v = t.get(key)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
                raise RoadFileError(f"{source}: tiles[{i}].{key} must be a finite number, got {v!r}")
            out.append(float(v))
    return Road(np.stack([xs, ys], axis=1), np.radians(hs), float(tile_size))


def load_road(path: str | Path) -> Road:
    """Read a road JSON file; errors name the file and the field."""
    p = Path(path)
    try:
        data = json.loads(p.read_text())
    except OSError as e:
        raise RoadFileError(f"{p}: cannot read road file ({e.strerror})") from None
    except json.JSONDecodeError as e:
        raise RoadFileError(f"{p}: not valid JSON ({e.msg} at line {e.lineno})") from None
    return road_from_dict(data, str(p))
