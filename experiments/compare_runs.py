"""Does a rerun reproduce a recorded run? Compares two run directories bit for bit.

    roadevo evolve --config experiments/readings/first.toml --seed 6 --out runs/check-6
    python experiments/compare_runs.py runs/check-6 docs/results/runs/seed-6

Compares every column of generations.csv except the wall-clock ``seconds`` and every best
genome, and prints the timing of the first run (median, 90th percentile and sum of its
generation seconds). Exit status 0 when the runs agree, 1 when they do not.

A run made on another kind of CPU rounds differently (docs/campaigns.md, "Same bits on the
same CPU"); ``--rtol`` also says, over the generations both runs have, the largest relative
difference of any statistic and the first generation where one exceeds RTOL, which tells
rounding (tiny, everywhere) from another course of evolution (from one generation on)::

    python experiments/compare_runs.py docs/results/worst-scene-late-3000/worst-scene-late-3000/seed-212 \
        docs/results/worst-scene-late-more/worst-scene-late/seed-212 --rtol 1e-3
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np


def read_rows(run: Path) -> list[dict]:
    with open(run / "generations.csv", newline="") as f:
        return list(csv.DictReader(f))


def relative_differences(a: list[dict], b: list[dict], rtol: float) -> tuple[float, int | None]:
    """Over the generations both record: the largest relative difference of any statistic
    (|x - y| / max(1, |y|), so that values near 0 compare absolutely; ``best_index`` is no
    statistic) and the first generation where one exceeds ``rtol`` (None when none does)."""
    largest, beyond = 0.0, None
    for g, (x, y) in enumerate(zip(a, b)):
        statistics = [k for k in x if k not in ("seconds", "generation", "best_index")]
        worst = max((abs(float(x[k]) - float(y[k])) / max(1.0, abs(float(y[k]))) for k in statistics), default=0.0)
        largest = max(largest, worst)
        if beyond is None and worst > rtol:
            beyond = g
    return largest, beyond


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="the rerun")
    ap.add_argument("recorded", type=Path, help="the recorded run")
    ap.add_argument("--rtol", type=float, default=None,
                    help="also report the first generation where a statistic differs by more than RTOL relative")
    args = ap.parse_args(argv)
    a, b = read_rows(args.run), read_rows(args.recorded)
    first_difference = next((i for i, (x, y) in enumerate(zip(a, b))
                             if {k: v for k, v in x.items() if k != "seconds"} != {k: v for k, v in y.items() if k != "seconds"}), None)
    both = [run / "best_genomes.npy" for run in (args.run, args.recorded)]
    if all(path.exists() for path in both):
        genomes_a, genomes_b = (np.load(path) for path in both)
        same_genomes = genomes_a.shape == genomes_b.shape and np.array_equal(genomes_a, genomes_b)
        genomes_line = "identical" if same_genomes else "differ"
    else:
        same_genomes, genomes_line = False, "not compared (" + ", ".join(str(p) for p in both if not p.exists()) + " missing)"
    seconds = np.array([float(r["seconds"]) for r in a])
    print(f"generations: {len(a)} vs {len(b)}")
    print("statistics: " + ("identical" if first_difference is None and len(a) == len(b) else
                            f"differ from generation {first_difference if first_difference is not None else min(len(a), len(b))}"))
    if args.rtol is not None:
        largest, beyond = relative_differences(a, b, args.rtol)
        print(f"statistics over the {min(len(a), len(b))} generations both have: largest relative difference {largest:.1e}, "
              + (f"first beyond {args.rtol:g} at generation {beyond}" if beyond is not None else f"none beyond {args.rtol:g}"))
    print(f"best genomes: {genomes_line}")
    print(f"{args.run}: generation seconds median {np.median(seconds):.3f}, p90 {np.percentile(seconds, 90):.3f}, "
          f"sum {seconds.sum() / 60:.1f} min")
    return 0 if (first_difference is None and len(a) == len(b) and same_genomes) else 1


if __name__ == "__main__":
    sys.exit(main())
