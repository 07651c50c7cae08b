"""Optimiser overhead: an optimiser's ask + tell per generation against the evaluation it serves.

    python benchmarks/optimizer_overhead.py [--generations 3] [--repeats 20] [--out FILE.json]

(``python -m benchmarks`` includes it, as the ``optimizer_*`` keys.)

For each optimiser on the paper's config (60 genomes × 6 trials of 180 steps, 243 genes):
the median wall time of one ask + tell (``repeats`` rounds told random fitness, after one
warm-up), and the median time of evaluating the genomes it asks for (``generations``
generations of the real loop: draw the environments, build their maps, run the trials).
Numba's threads: all cores unless NUMBA_NUM_THREADS says otherwise (the JSON records it).
CMA-ES's eigendecomposition and products run in NumPy's BLAS, whose threads fight Numba's
and other processes' for the cores: compare with OPENBLAS_NUM_THREADS=1 (as multi-run
workers set it) on a busy machine.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time


def measure(name: str, generations: int, repeats: int) -> dict:
    import numpy as np

    import roadevo
    from roadevo.evolution.run import STREAM_ASK, STREAM_BREEDING, STREAM_INITIAL, rng_for, run_generation
    from roadevo.scene.world_map import MapBuffer

    cfg = roadevo.resolve_config(optimizer={"name": name})
    opt = roadevo.get_optimizer(name)
    params = opt.params_of(cfg)
    state = opt.init(rng=rng_for(cfg, STREAM_INITIAL, 0), params=params, n_genes=roadevo.N_GENES)
    overhead = []
    fake = np.random.default_rng(0)
    for r in range(repeats + 1):
        t0 = time.perf_counter()
        x, state = opt.ask(rng=rng_for(cfg, STREAM_ASK, r), state=state, params=params)
        state = opt.tell(rng=rng_for(cfg, STREAM_BREEDING, r), state=state, population=x, fitness=fake.normal(size=len(x)), params=params)
        if r:  # the first round pays for imports and first-time allocations
            overhead.append(time.perf_counter() - t0)
    evaluation = []
    buffer = MapBuffer()
    for g in range(generations + 1):
        x, state = opt.ask(rng=rng_for(cfg, STREAM_ASK, g), state=state, params=params)
        t0 = time.perf_counter()
        fitness, _, _ = run_generation(cfg, g, x, buffer)
        if g:  # the first generation compiles (or loads) the engine
            evaluation.append(time.perf_counter() - t0)
        state = opt.tell(rng=rng_for(cfg, STREAM_BREEDING, g), state=state, population=x, fitness=fitness, params=params)
    ask_tell, evaluate = statistics.median(overhead), statistics.median(evaluation)
    return {"optimizer": name, "population": len(x), "ask_tell_ms": 1000 * ask_tell, "evaluation_s": evaluate,
            "overhead_pct_of_evaluation": 100 * ask_tell / evaluate}


def measure_optimizers(generations: int, repeats: int) -> dict:
    """The suite's keys: ``optimizer_NAME_ask_tell_ms``, ``_evaluation_s``, ``_overhead_pct``;
    an optimiser whose optional library is missing gets ``optimizer_NAME_error`` instead."""
    from roadevo.errors import OptionalDependencyError
    from roadevo.optim import OPTIMIZER_NAMES

    out = {}
    for name in OPTIMIZER_NAMES:
        key = "optimizer_" + name.replace("-", "_")
        try:
            r = measure(name, generations, repeats)
        except OptionalDependencyError as e:
            out[key + "_error"] = str(e)
            continue
        out[key + "_ask_tell_ms"] = r["ask_tell_ms"]
        out[key + "_evaluation_s"] = r["evaluation_s"]
        out[key + "_overhead_pct"] = r["overhead_pct_of_evaluation"]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--generations", type=int, default=3, help="evaluated generations per optimiser (default 3)")
    ap.add_argument("--repeats", type=int, default=20, help="timed ask + tell rounds per optimiser (default 20)")
    ap.add_argument("--optimizers", nargs="+", default=["ga", "cma-es", "snes"])
    ap.add_argument("--out", help="also write the JSON here")
    args = ap.parse_args(argv)
    import numba

    rows = [measure(name, args.generations, args.repeats) for name in args.optimizers]
    result = {"numba_threads": numba.config.NUMBA_NUM_THREADS, "openblas_threads": os.environ.get("OPENBLAS_NUM_THREADS"),
              "load_average_1min": os.getloadavg()[0], "optimizers": rows}
    for r in rows:
        print(f"{r['optimizer']:7s} ask+tell {r['ask_tell_ms']:8.2f} ms   evaluation {r['evaluation_s']:6.2f} s   "
              f"overhead {r['overhead_pct_of_evaluation']:6.2f} %")
    if args.out:
        with open(args.out, "w") as f:
            json.dump(result, f, indent=1)
            f.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
