"""Does a rerun reproduce a recorded run? Compares two run directories bit for bit.

    roadevo evolve --config experiments/readings/first.toml --seed 6 --out runs/check-6
    python experiments/compare_runs.py runs/check-6 docs/results/runs/seed-6

Compares every column of generations.csv except the wall-clock ``seconds`` and every best
genome, and prints the timing of the first run (median, 90th percentile and sum of its
generation seconds). Exit status 0 when the runs agree, 1 when they do not.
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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="the rerun")
    ap.add_argument("recorded", type=Path, help="the recorded run")
    args = ap.parse_args(argv)
    a, b = read_rows(args.run), read_rows(args.recorded)
    first_difference = next((i for i, (x, y) in enumerate(zip(a, b))
                             if {k: v for k, v in x.items() if k != "seconds"} != {k: v for k, v in y.items() if k != "seconds"}), None)
    genomes_a = np.load(args.run / "best_genomes.npy")
    genomes_b = np.load(args.recorded / "best_genomes.npy")
    same_genomes = genomes_a.shape == genomes_b.shape and np.array_equal(genomes_a, genomes_b)
    seconds = np.array([float(r["seconds"]) for r in a])
    print(f"generations: {len(a)} vs {len(b)}")
    print("statistics: " + ("identical" if first_difference is None and len(a) == len(b) else f"differ from generation {first_difference}"))
    print(f"best genomes: {'identical' if same_genomes else 'differ'}")
    print(f"{args.run}: generation seconds median {np.median(seconds):.3f}, p90 {np.percentile(seconds, 90):.3f}, "
          f"sum {seconds.sum() / 60:.1f} min")
    return 0 if (first_difference is None and len(a) == len(b) and same_genomes) else 1


if __name__ == "__main__":
    sys.exit(main())
