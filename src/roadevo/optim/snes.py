"""Separable natural evolution strategy (SNES; Schaul, Glasmachers & Schmidhuber 2011), in NumPy.

A Gaussian per gene, N(mean, sigma²), sampled with mirrored noise (each draw ε and its
opposite −ε, which halves the variance of the gradient estimate) and updated by the
natural gradient of rank-based utilities (so only the order of the fitness values
matters, and a non-finite fitness simply ranks last). It is the diagonal member of the
NES family that neuroevolution users reach for when a full covariance is too costly;
its ask and tell cost O(population × genes).

Bounds: a sample is clipped to [0, 1] before it is evaluated, and the update uses the
unclipped noise ε (kept in the state between ask and tell); the mean is kept in [0, 1].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from roadevo.optim.ga_operators import rank
from roadevo.optim.interface import Optimizer


@dataclass(frozen=True)
class SNESParams:
    """Settings of SNES."""

    population: int = 60
    """Genomes sampled per generation, even (mirrored pairs); 60, the GA's, makes a
    generation cost the same number of trials."""
    sigma: float = 0.2
    """Initial standard deviation of every gene (genes lie in [0, 1])."""
    mean_learning_rate: float = 1.0
    """Step of the mean along its natural gradient (the NES default, 1)."""
    sigma_learning_rate: float = 0.109
    """Step of log sigma: the NES default (3 + ln n) / (5 √n) = 0.109 for n = 243 genes."""
    start: str = "uniform"
    """Initial mean: 'uniform' (each gene from U[0, 1], like a GA genome) or 'centre' (0.5:
    every weight and bias 0)."""


def utilities(fitness: np.ndarray) -> np.ndarray:
    """NES fitness shaping: weight of each genome from its rank, max(0, ln(n/2 + 1) − ln k)
    normalised, minus 1/n (k = 1 for the fittest); they sum to 0."""
    n = fitness.size
    k = np.arange(1, n + 1)
    w = np.maximum(0.0, math.log(n / 2 + 1) - np.log(k))
    w = w / w.sum() - 1.0 / n
    out = np.empty(n)
    out[rank(fitness)] = w
    return out


def initial_mean(rng: np.random.Generator, start: str, n_genes: int) -> np.ndarray:
    """The search distribution's first centre (shared with CMA-ES)."""
    return rng.random(n_genes) if start == "uniform" else np.full(n_genes, 0.5)


def init(*, rng: np.random.Generator, params: SNESParams, n_genes: int) -> dict:
    return {"mean": initial_mean(rng, params.start, n_genes), "sigma": np.full(n_genes, params.sigma)}


def ask(*, rng: np.random.Generator, state: dict, params: SNESParams) -> tuple[np.ndarray, dict]:
    """``population`` mirrored samples, clipped to [0, 1]; the noise is kept for ``tell``."""
    half = rng.standard_normal((params.population // 2, state["mean"].size))
    noise = np.concatenate([half, -half])
    population = np.clip(state["mean"] + state["sigma"] * noise, 0.0, 1.0)
    return population, {"mean": state["mean"], "sigma": state["sigma"], "noise": noise}


def tell(*, rng: np.random.Generator, state: dict, population: np.ndarray, fitness: np.ndarray, params: SNESParams) -> dict:
    noise = state["noise"]
    if fitness.shape != (noise.shape[0],):
        raise ValueError(f"SNES asked for {noise.shape[0]} genomes but was told {fitness.shape} fitness values")
    u = utilities(np.asarray(fitness, dtype=np.float64))
    mean = np.clip(state["mean"] + params.mean_learning_rate * state["sigma"] * (u @ noise), 0.0, 1.0)
    sigma = state["sigma"] * np.exp(0.5 * params.sigma_learning_rate * (u @ (noise * noise - 1.0)))
    return {"mean": mean, "sigma": sigma}


def step_size(state: dict) -> float:
    """The genes' mean standard deviation σ."""
    return float(np.mean(state["sigma"]))


OPTIMIZER = Optimizer("snes", init, ask, tell, params_of=lambda cfg: cfg.optimizer.snes, population_size=lambda p: p.population,
                      step_size=step_size)
