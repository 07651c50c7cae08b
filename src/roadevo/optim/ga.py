"""The paper's genetic algorithm (:mod:`roadevo.optim.ga_operators`) through the ask/tell interface.

Its state between ``tell`` and ``ask`` is the next population; ``ask`` hands it out and keeps
nothing (the run holds the population it evaluates), ``tell`` breeds the next one from it.
The calls are exactly the ones the generation loop made before the interface existed, with
the same generators, so runs are bit-identical to the recorded ones.
"""

from __future__ import annotations

import numpy as np

from roadevo.optim.ga_operators import GAParams, initial_population, next_generation
from roadevo.optim.interface import Optimizer


def init(*, rng: np.random.Generator, params: GAParams, n_genes: int) -> dict:
    """Genes uniform in [0, 1]."""
    return {"population": initial_population(rng, params, n_genes)}


def ask(*, rng: np.random.Generator, state: dict, params: GAParams) -> tuple[np.ndarray, dict]:
    """The bred population (no randomness: breeding happened in ``tell``)."""
    return state["population"], {}


def tell(*, rng: np.random.Generator, state: dict, population: np.ndarray, fitness: np.ndarray, params: GAParams) -> dict:
    """Elites, then children of the best parents (:func:`roadevo.optim.ga_operators.next_generation`)."""
    return {"population": next_generation(rng, population, fitness, params)}


OPTIMIZER = Optimizer("ga", init, ask, tell, params_of=lambda cfg: cfg.ga, population_size=lambda p: p.population)
