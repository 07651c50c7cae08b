"""CMA-ES (Hansen's covariance matrix adaptation evolution strategy) from the ``cmaes`` library.

Why ``cmaes`` (CyberAgent AI Lab, the CMA-ES behind Optuna's sampler) rather than ``pycma``:
it is small and NumPy-only, takes box bounds as an argument, and draws its samples from
one generator object that we can hand in, so every generation's randomness is an argument
here as everywhere else in roadevo. ``pycma`` samples from NumPy's global generator unless
given a ``randn`` callable in its options, which its checkpoints (pickles) then have to carry.

The library minimises: we tell it −fitness (roadevo maximises: :mod:`roadevo.api`), and +inf for a
non-finite fitness so that it ranks last. Bounds [0, 1]: each sample is drawn once and
clipped into the box (the library's own repair; its default of resampling up to 100 times
until all 243 genes fall inside would almost always fail and cost 100 samples per genome).
``ask`` samples the population in one matrix product from the library's eigendecomposition
(see there); ``tell`` is the library's.

The state is the library's object with everything but its generator, pickled into a byte
array (plus the library version: a checkpoint from another version is refused, since the
object's layout may differ). We pickle the object's attributes ourselves: the library's
own pickling keeps only the upper triangle of C, which would change bits on resume.
"""

from __future__ import annotations

import pickle
from dataclasses import dataclass

import numpy as np

from roadevo.errors import OptionalDependencyError
from roadevo.optim.interface import Optimizer
from roadevo.optim.snes import initial_mean

REQUIREMENT = "'roadevo[cmaes]'  (or: pip install cmaes)"


@dataclass(frozen=True)
class CMAESParams:
    """Settings of CMA-ES (the rest are the library's defaults for the dimension)."""

    population: int = 60
    """Genomes sampled per generation (λ); 60, the GA's, makes a generation cost the same
    number of trials."""
    sigma: float = 0.2
    """Initial step size in gene units (genes lie in [0, 1]: a fifth of the range)."""
    start: str = "uniform"
    """Initial mean: 'uniform' (each gene from U[0, 1], like a GA genome) or 'centre' (0.5:
    every weight and bias 0)."""


def _cmaes():
    import cmaes

    return cmaes


def _freeze(es) -> dict:
    fields = {k: v for k, v in vars(es).items() if k != "_rng"}
    return {"cma": np.frombuffer(pickle.dumps(fields, protocol=4), dtype=np.uint8).copy(),
            "cmaes_version": np.array(_cmaes().__version__)}


def _thaw(state: dict, rng: np.random.Generator):
    cmaes = _cmaes()
    saved = str(state["cmaes_version"])
    if saved != cmaes.__version__:
        raise OptionalDependencyError(f"this CMA-ES state was written by cmaes {saved}; installed is {cmaes.__version__}: "
                         f"pip install cmaes=={saved} to continue it")
    es = cmaes.CMA.__new__(cmaes.CMA)
    es.__dict__.update(pickle.loads(state["cma"].tobytes()))
    es._rng = np.random.RandomState(rng.bit_generator)  # its draws come from the generator handed in
    return es


def init(*, rng: np.random.Generator, params: CMAESParams, n_genes: int) -> dict:
    bounds = np.tile([0.0, 1.0], (n_genes, 1))
    es = _cmaes().CMA(mean=initial_mean(rng, params.start, n_genes), sigma=params.sigma, bounds=bounds,
                      n_max_resampling=0, seed=0, population_size=params.population)
    return _freeze(es)


def ask(*, rng: np.random.Generator, state: dict, params: CMAESParams) -> tuple[np.ndarray, dict]:
    """The library's sampling, x = clip(m + σ B D z), done for the whole population at once:
    its ``ask()`` forms B·diag(D) again for every genome, 60 matrix products of 243 × 243."""
    es = _thaw(state, rng)
    B, D = es._eigen_decomposition()
    z = es._rng.randn(params.population, es.dim)  # the draws of ``population`` calls of its ask()
    population = np.clip(es.mean + es._sigma * (z @ (B * D).T), 0.0, 1.0)
    return population, _freeze(es)


def tell(*, rng: np.random.Generator, state: dict, population: np.ndarray, fitness: np.ndarray, params: CMAESParams) -> dict:
    es = _thaw(state, rng)
    f = np.asarray(fitness, dtype=np.float64)
    cost = np.where(np.isfinite(f), -f, np.inf)
    es.tell([(x, float(c)) for x, c in zip(population, cost)])
    return _freeze(es)


def step_size(state: dict) -> float:
    """The overall step size σ (the covariance matrix scales it per direction)."""
    return float(_thaw(state, np.random.default_rng(0))._sigma)  # thawing draws nothing


OPTIMIZER = Optimizer("cma-es", init, ask, tell, params_of=lambda cfg: cfg.optimizer.cma_es,
                      population_size=lambda p: p.population, requires=("cmaes", REQUIREMENT), step_size=step_size)
