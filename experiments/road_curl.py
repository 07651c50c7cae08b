"""How far the paper's distance term D_a / D_r can exceed 1 on the roads evolution draws.

D_r (equation 5) is the straight-line distance from a road's first tile to its last. A road
with sharp bends can curl, so that part of it lies farther from the start than its end: an
agent that follows it there, and leaves the road, is rewarded with D_a / D_r > 1. For each
config this reads the roads of every ``--every``-th generation (``draw_environments``, the
evolution's own) and reports, per road, the farthest tile centre from the start over D_r.

    python experiments/road_curl.py experiments/readings/lab.toml \\
        --variant diverse-roads environments.roads_per_generation=4 environments.bound_deg=30 \\
        --variant sharp-roads environments.roads_per_generation=4 environments.bound_deg=40
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

import roadevo


def curl(centres: np.ndarray) -> float:
    """The farthest tile centre's distance from the first, over the last one's."""
    d = np.linalg.norm(centres - centres[0], axis=1)
    return float(d.max() / d[-1])


def overrides(pairs: list[str]) -> dict:
    out: dict = {}
    for pair in pairs:
        key, _, value = pair.partition("=")
        table, _, field = key.partition(".")
        if not field or not value:
            raise SystemExit(f"--variant: expected TABLE.FIELD=VALUE, got {pair!r}")
        out.setdefault(table, {})[field] = float(value) if "." in value else int(value)
    return out


def road_curls(cfg, generations: int, every: int) -> np.ndarray:
    roads = {}
    for g in range(0, generations, every):
        for e in roadevo.draw_environments(cfg, g):
            roads[(g, id(e.road))] = e.road  # the scenes of a generation share its roads
    return np.array([curl(r.centres) for r in roads.values()])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("config", help="base config (TOML)")
    ap.add_argument("--variant", nargs="+", action="append", default=[], metavar=("NAME", "KEY=VALUE"),
                    help="a name and overrides of the base config (repeatable)")
    ap.add_argument("--generations", type=int, default=500)
    ap.add_argument("--every", type=int, default=5, help="every N-th generation's roads (default 5)")
    args = ap.parse_args(argv)
    variants = [("base", {})] + [(v[0], overrides(v[1:])) for v in args.variant]
    print("| config | roads | curl > 1.05 | curl > 1.5 | largest curl |\n|---|---:|---:|---:|---:|")
    for name, over in variants:
        r = road_curls(roadevo.resolve_config(args.config, **over), args.generations, args.every)
        print(f"| {name} | {len(r)} | {np.mean(r > 1.05) * 100:.1f} % | {np.mean(r > 1.5) * 100:.1f} % | {r.max():.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
