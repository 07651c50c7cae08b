"""How an evolution strategy's population spreads, generation by generation: does it go flat?

Runs CMA-ES or SNES (``roadevo.optim``) in memory on a config's generations (the lab reading by
default) and prints, every ``--every`` generations, the best and mean fitness, the fitness
standard deviation (below ``roadevo.optim.restarts.FLAT_STD`` the generation is flat), the
strategy's step size, the genes' spread across the population and the share of genes clipped
to [0, 1]. Nothing is written to disk; use it to choose a start and step size before a run.

    python experiments/strategy_spread.py --optimizer cma-es --sigma 0.2 --start uniform --generations 70
    python experiments/strategy_spread.py --optimizer cma-es --sigma 0.02 --start centre --generations 120
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

import roadevo
from roadevo.evolution.run import STREAM_ASK, STREAM_BREEDING, STREAM_INITIAL, rng_for
from roadevo.optim.restarts import FLAT_STD

LAB = Path(__file__).resolve().parent / "readings" / "lab.toml"
SETTINGS = {"cma-es": "cma_es", "snes": "snes"}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", type=Path, default=LAB, help="base config (default: the lab reading)")
    ap.add_argument("--optimizer", choices=sorted(SETTINGS), default="cma-es")
    ap.add_argument("--sigma", type=float, default=0.2)
    ap.add_argument("--start", choices=["uniform", "centre"], default="uniform")
    ap.add_argument("--generations", type=int, default=100)
    ap.add_argument("--seed", type=int, default=201)
    ap.add_argument("--every", type=int, default=5)
    a = ap.parse_args(argv)
    cfg = roadevo.resolve_config(a.config, seed=a.seed, optimizer={
        "name": a.optimizer, SETTINGS[a.optimizer]: {"sigma": a.sigma, "start": a.start}})
    opt = roadevo.get_optimizer(a.optimizer)
    params = opt.params_of(cfg)
    state = opt.init(rng=rng_for(cfg, STREAM_INITIAL, 0), params=params, n_genes=roadevo.N_GENES)
    print("| generation | best | mean | std | flat | step size | gene spread | clipped |\n|---:|---:|---:|---:|---|---:|---:|---:|")
    flat = 0
    for g in range(a.generations):
        x, state = opt.ask(rng=rng_for(cfg, STREAM_ASK, g), state=state, params=params)
        f = roadevo.evaluate(x, roadevo.draw_environments(cfg, g), config=cfg).individual_fitness()
        state = opt.tell(rng=rng_for(cfg, STREAM_BREEDING, g), state=state, population=x, fitness=f, params=params)
        flat += f.std() < FLAT_STD
        if g % a.every == 0 or g == a.generations - 1:
            print(f"| {g} | {f.max():.1f} | {f.mean():.1f} | {f.std():.2f} | {'yes' if f.std() < FLAT_STD else ''} | "
                  f"{opt.step_size(state):.4f} | {x.std(axis=0).mean():.4f} | {np.mean((x == 0) | (x == 1)):.3f} |", flush=True)
    print(f"\n{flat} of {a.generations} generations flat")
    return 0


if __name__ == "__main__":
    sys.exit(main())
