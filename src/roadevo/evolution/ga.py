"""The paper's genetic algorithm as small pure operators over (population, genes) arrays.

Higher fitness is better. A non-finite fitness ranks below every finite one, so it
can never be an elite or a parent while finite ones exist. Randomness always comes
in as a ``numpy.random.Generator``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class GAParams:
    """Settings of the genetic algorithm (paper values)."""

    population: int = 60
    """Genotypes per generation."""
    elites: int = 3
    """Best genotypes copied unchanged into the next generation."""
    parents: int = 30
    """Only the best this many genotypes breed."""
    crossover_rate: float = 0.3
    """Probability that a child is made by one-point crossover of two parents."""
    mutation_rate: float = 0.05
    """Per-gene probability of a Gaussian offset."""
    mutation_sigma: float = 0.1
    """Standard deviation of that offset."""


def rank(fitness: np.ndarray) -> np.ndarray:
    """Indices from best to worst; NaN and ±inf rank last; ties keep index order (stable)."""
    f = np.asarray(fitness, dtype=np.float64)
    key = np.where(np.isfinite(f), f, -np.inf)
    return np.argsort(-key, kind="stable")


def linear_ranking_probabilities(n_parents: int) -> np.ndarray:
    """Selection probability of the parent of rank r (0 = best): proportional to n_parents − r."""
    w = np.arange(n_parents, 0, -1, dtype=np.float64)
    return w / w.sum()


def select_parents(rng: np.random.Generator, order: np.ndarray, n_parents: int, n_draws: int) -> np.ndarray:
    """Draw ``n_draws`` parent indices from the best ``n_parents`` of ``order`` by linear ranking."""
    ranks = rng.choice(n_parents, size=n_draws, p=linear_ranking_probabilities(n_parents))
    return order[ranks]


def one_point_crossover(rng: np.random.Generator, first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """Children (n, genes): genes before a uniform cut point in 1..genes-1 from ``first``, the rest from ``second``."""
    n, genes = first.shape
    cut = rng.integers(1, genes, size=n)
    take_first = np.arange(genes)[None, :] < cut[:, None]
    return np.where(take_first, first, second)


def gaussian_mutation(rng: np.random.Generator, genomes: np.ndarray, rate: float, sigma: float) -> np.ndarray:
    """Each gene gets N(0, sigma) added with probability ``rate``; results clamped to [0, 1]."""
    hit = rng.random(genomes.shape) < rate
    offsets = rng.normal(0.0, sigma, genomes.shape)
    return np.clip(genomes + np.where(hit, offsets, 0.0), 0.0, 1.0)


def initial_population(rng: np.random.Generator, params: GAParams, genes: int) -> np.ndarray:
    """Genes drawn uniformly from [0, 1]."""
    return rng.random((params.population, genes))


def next_generation(rng: np.random.Generator, population: np.ndarray, fitness: np.ndarray, params: GAParams) -> np.ndarray:
    """Elites unchanged, then children of the best ``parents`` (crossover with probability
    ``crossover_rate``, else a copy of one parent), all children mutated."""
    order = rank(fitness)
    n_children = params.population - params.elites
    elites = population[order[: params.elites]]
    mothers = population[select_parents(rng, order, params.parents, n_children)]
    fathers = population[select_parents(rng, order, params.parents, n_children)]
    crossed = rng.random(n_children) < params.crossover_rate
    children = np.where(crossed[:, None], one_point_crossover(rng, mothers, fathers), mothers)
    children = gaussian_mutation(rng, children, params.mutation_rate, params.mutation_sigma)
    return np.concatenate([elites, children])
