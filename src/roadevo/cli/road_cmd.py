"""``roadevo road``: write a road (random, constant bend or straight) as a JSON file."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from roadevo.errors import OutputError, UsageError
from roadevo.scene.road import DEFAULT_TILE_ANGLES, TILE_ANGLE_READINGS, bend_road, random_road, save_road, straight_road

# Evolution uses 20-tile roads; the post-evaluation bends and straights are longer (28 m).
DEFAULT_TILES = {"random": 20, "bend": 28, "straight": 28}
DEFAULT_BOUND_DEG = 20.0
DEFAULT_ANGLE_DEG = 20.0

EPILOG = """\
The file holds {"tile_size": 1.4, "tiles": [{"x": 0.0, "y": 0.0, "heading_deg": 0.0}, ...]}:
tile centres in metres in the world frame (x forward at heading 0, y to the left), headings
in degrees counter-clockwise. Tile 0 is at the origin with heading 0. Extra keys are allowed
when you write such a file yourself.

examples:
  roadevo road --kind random --seed 7 --out road.json
  roadevo road --kind random --bound 40 --first right --seed 7 --out road40.json
  roadevo road --kind random --tile-angles absolute --seed 7 --out wander.json
  roadevo road --kind bend --angle 30 --out bend30.json
  roadevo road --kind straight --tiles 10 --out straight.json
"""


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "road",
        help="write a road (random, constant bend or straight) as JSON",
        description="Generate a road of square 1.40 m tiles, each 0.75 tile sizes ahead of the last, and write it as JSON.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--kind",
        choices=("random", "bend", "straight"),
        required=True,
        help="random: the paper's generator (each tile turns by a uniform random angle within ±BOUND, "
        "cumulatively); bend: every tile turns by ANGLE, reversing direction each time the turn "
        "reaches 110°; straight: no turns",
    )
    p.add_argument(
        "--bound",
        type=float,
        metavar="DEG",
        help=f"random roads only: largest turn per tile, in degrees (default {DEFAULT_BOUND_DEG:g}, as in evolution)",
    )
    p.add_argument(
        "--angle",
        type=float,
        metavar="DEG",
        help=f"bend roads only: turn per tile, in degrees, > 0 (default {DEFAULT_ANGLE_DEG:g}; the paper uses 20, 30, 40)",
    )
    p.add_argument(
        "--tile-angles",
        choices=TILE_ANGLE_READINGS,
        help="random roads only: how a tile's random angle is read, as environments.tile_angles (default "
        "cumulative: the tile turns by it; absolute: it is the tile's heading, off tile 0's)",
    )
    p.add_argument(
        "--tiles",
        type=int,
        metavar="N",
        help="number of tiles, >= 2 (default: 20 for random, 28 for bend and straight)",
    )
    p.add_argument(
        "--first",
        choices=("left", "right"),
        help="direction of the first turn, random and bend roads only (default left; for random roads "
        "only the sign of the first random turn is forced)",
    )
    p.add_argument(
        "--seed",
        type=int,
        metavar="S",
        help="random roads only, and required for them: seed of numpy.random.default_rng, so the road can be regenerated",
    )
    p.add_argument("--out", type=Path, required=True, metavar="FILE.json", help="road file to write (parent folders are created)")
    p.set_defaults(func=run)


def build_road(args):
    """The road the arguments ask for; rejects options that do not apply to the kind."""
    kind = args.kind
    inapplicable = {
        "--bound": args.bound is not None and kind != "random",
        "--seed": args.seed is not None and kind != "random",
        "--tile-angles": args.tile_angles is not None and kind != "random",
        "--angle": args.angle is not None and kind != "bend",
        "--first": args.first is not None and kind == "straight",
    }
    for flag, bad in inapplicable.items():
        if bad:
            raise UsageError(f"{flag} does not apply to --kind {kind}")
    n_tiles = DEFAULT_TILES[kind] if args.tiles is None else args.tiles
    if n_tiles < 2:
        raise UsageError(f"--tiles must be at least 2, got {n_tiles}")
    first = args.first or "left"
    if kind == "random":
        if args.seed is None:
            raise UsageError("--seed is required with --kind random (it makes the road reproducible)")
        bound = DEFAULT_BOUND_DEG if args.bound is None else args.bound
        if not (math.isfinite(bound) and 0 <= bound <= 180):
            raise UsageError(f"--bound must be a number of degrees in [0, 180], got {bound:g}")
        return random_road(np.random.default_rng(args.seed), n_tiles, bound, first,
                           tile_angles=args.tile_angles or DEFAULT_TILE_ANGLES)
    if kind == "bend":
        angle = DEFAULT_ANGLE_DEG if args.angle is None else args.angle
        if not (math.isfinite(angle) and 0 < angle <= 180):
            raise UsageError(f"--angle must be a number of degrees in (0, 180], got {angle:g}; use --first for the direction")
        return bend_road(angle, n_tiles, first)
    return straight_road(n_tiles)


def run(args) -> int:
    road = build_road(args)
    try:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        save_road(road, args.out)
    except OSError as e:
        raise OutputError(f"{args.out}: cannot write road file ({e.strerror or e})") from None
    print(f"wrote {args.out}: {road.n_tiles} tiles, {road.length():.2f} m along the centres")
    return 0
