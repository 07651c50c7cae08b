"""A/B: the engine's full-length generation (60 cruising genomes × 6 environments, 180 steps,
one thread) under two source trees, alternating, so that a change's cost is compared on the same
machine back to back. Each side runs in its own process; each prints its best of ``--repeats``.

    git worktree add /tmp/before COMMIT
    python benchmarks/engine_ab.py --before /tmp/before/src --after src --pairs 6

Prints one JSON line per run and the two sides' minimum and median seconds, and checks that both
sides give the same trial fitness (the change must not alter the paper's path).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys

ONE_SIDE = r"""
import json, sys, time
import numba
numba.set_num_threads(1)
sys.path.insert(0, sys.argv[2])  # this tree's benchmarks/: its genomes and roads, whichever roadevo runs them
from engine_speed import cruising_genomes, full_length_environments
from roadevo.trial.engine import TrialEngine, TrialSettings

g = cruising_genomes(60)
engine = TrialEngine(full_length_environments(), TrialSettings())
engine.run(g)
best = float("inf")
for _ in range(int(sys.argv[1])):
    t = time.perf_counter()
    res = engine.run(g)
    best = min(best, time.perf_counter() - t)
assert (res.steps == 180).all(), "a full-length trial ended early"
print(json.dumps({"seconds": best, "steps": int(res.steps.sum()), "fitness_sum": float(res.fitness.sum())}))
"""


def run_side(src: str, repeats: int) -> dict:
    env = {**os.environ, "PYTHONPATH": os.path.abspath(src), "NUMBA_NUM_THREADS": "1"}
    here = os.path.dirname(os.path.abspath(__file__))
    out = subprocess.run([sys.executable, "-c", ONE_SIDE, str(repeats), here], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--before", required=True, help="the src/ folder of the tree before the change")
    ap.add_argument("--after", required=True, help="the src/ folder of the tree after it")
    ap.add_argument("--pairs", type=int, default=6, help="alternating before/after pairs (default 6)")
    ap.add_argument("--repeats", type=int, default=10, help="timed engine calls per run, best taken (default 10)")
    a = ap.parse_args(argv)
    times: dict[str, list[float]] = {"before": [], "after": []}
    fitness = set()
    for _ in range(a.pairs):
        for side, src in (("before", a.before), ("after", a.after)):
            r = run_side(src, a.repeats)
            times[side].append(r["seconds"])
            fitness.add(r["fitness_sum"])
            print(json.dumps({"side": side, **r}))
    for side, t in times.items():
        print(f"{side}: min {min(t):.3f} s, median {statistics.median(t):.3f} s over {len(t)} runs")
    if len(fitness) != 1:
        print(f"the two sides' trials differ: fitness sums {sorted(fitness)}")
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
