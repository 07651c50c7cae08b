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
import numpy as np
from roadevo.controller import ctrnn
from roadevo.scene.road import straight_road
from roadevo.scene.scenes import colour_scene
from roadevo.trial.engine import Environment, TrialEngine, TrialSettings

road = straight_road(40)  # long enough that a cruising robot never reaches its end in 180 steps
envs = [Environment(colour_scene(s, 0, 0.6), road, 0.0, 1000 + s + 3 * k) for k in range(2) for s in (1, 2, 3)]
g = np.full((60, ctrnn.N_GENES), 0.5)
g[:, ctrnn.BIAS_HIDDEN] = 1.0
w_out = np.full((6, 7), 0.5)
w_out[:, [1, 3]] = 1.0
w_out[:, [0, 2]] = 0.0
g[:, ctrnn.W_OUT] = w_out.ravel()
g[:, ctrnn.W_IN] += np.random.default_rng(0).normal(0, 1e-4, (60, 150))
engine = TrialEngine(envs, TrialSettings())
engine.run(g)
best = float("inf")
for _ in range(int(sys.argv[1])):
    t = time.perf_counter()
    res = engine.run(g)
    best = min(best, time.perf_counter() - t)
print(json.dumps({"seconds": best, "steps": int(res.steps.sum()), "fitness_sum": float(res.fitness.sum())}))
"""


def run_side(src: str, repeats: int) -> dict:
    env = {**os.environ, "PYTHONPATH": os.path.abspath(src), "NUMBA_NUM_THREADS": "1"}
    out = subprocess.run([sys.executable, "-c", ONE_SIDE, str(repeats)], env=env, capture_output=True, text=True, check=True)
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
