"""The paper's genetic algorithm as small pure operators over (population, genes) arrays.

Higher fitness is better. A non-finite fitness ranks below every finite one, so it
can never be an elite or a parent while finite ones exist. Randomness always comes
in as a ``numpy.random.Generator``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SELECTION_SCHEMES = ("linear-ranking", "proportional-above-baseline")
"""How parents are drawn from the best ``parents`` genotypes (``GAParams.selection``)."""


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
    selection: str = "proportional-above-baseline"
    """How the best ``parents`` are drawn: 'proportional-above-baseline' (the default: the
    paper's "fitness-proportional selection from the 30 best" as this group's simulator code
    does it, roulette with weight F_i − F of the best genotype left out) or 'linear-ranking'
    (rank r of P drawn with weight P − r; roadevo's first reading of the paper's "linear
    ranking")."""


def rank(fitness: np.ndarray) -> np.ndarray:
    """Indices from best to worst; NaN and ±inf rank last; ties keep index order (stable)."""
    f = np.asarray(fitness, dtype=np.float64)
    key = np.where(np.isfinite(f), f, -np.inf)
    return np.argsort(-key, kind="stable")


def linear_ranking_probabilities(n_parents: int) -> np.ndarray:
    """Selection probability of the parent of rank r (0 = best): proportional to n_parents − r."""
    w = np.arange(n_parents, 0, -1, dtype=np.float64)
    return w / w.sum()


def proportional_above_baseline_probabilities(sorted_fitness: np.ndarray, n_parents: int) -> np.ndarray | None:
    """Selection probability of each of the best ``n_parents`` (``sorted_fitness``: the whole
    population's fitness, best first): proportional to F_r − F_b, where F_b is the fitness of
    the best genotype left out (0 when none is: plain fitness-proportional). None when those
    weights sum to nothing usable (a flat top), where the lab's roulette falls back to a
    uniform draw over the whole population.

    A non-finite baseline (a left-out genotype whose fitness is NaN or ±inf) is replaced by
    the lowest finite fitness, and non-finite parents get weight 0."""
    f = np.asarray(sorted_fitness, dtype=np.float64)
    finite = np.isfinite(f)
    if n_parents < f.size:
        baseline = f[n_parents] if finite[n_parents] else (f[finite].min() if finite.any() else 0.0)
    else:
        baseline = 0.0
    w = np.where(finite[:n_parents], f[:n_parents] - baseline, 0.0)
    w = np.maximum(w, 0.0)
    total = w.sum()
    if not (np.isfinite(total) and total > 0.0):
        return None
    return w / total


def select_parents(rng: np.random.Generator, order: np.ndarray, n_parents: int, n_draws: int,
                   fitness: np.ndarray | None = None, scheme: str = "linear-ranking") -> np.ndarray:
    """Draw ``n_draws`` parent indices from the best ``n_parents`` of ``order`` (best first) by
    ``scheme`` (see :data:`SELECTION_SCHEMES`; the proportional scheme needs ``fitness``)."""
    if scheme == "linear-ranking":
        ranks = rng.choice(n_parents, size=n_draws, p=linear_ranking_probabilities(n_parents))
        return order[ranks]
    if scheme == "proportional-above-baseline":
        if fitness is None:
            raise ValueError("proportional-above-baseline selection needs the fitness")
        p = proportional_above_baseline_probabilities(np.asarray(fitness, dtype=np.float64)[order], n_parents)
        if p is None:
            return order[rng.integers(0, order.size, size=n_draws)]
        return order[rng.choice(n_parents, size=n_draws, p=p)]
    raise ValueError(f"unknown selection scheme {scheme!r}: expected one of {', '.join(SELECTION_SCHEMES)}")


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
    """Elites unchanged, then children of the best ``parents`` drawn by ``params.selection`` (crossover with probability
    ``crossover_rate``, else a copy of one parent), all children mutated."""
    order = rank(fitness)
    n_children = params.population - params.elites
    elites = population[order[: params.elites]]
    mothers = population[select_parents(rng, order, params.parents, n_children, fitness, params.selection)]
    fathers = population[select_parents(rng, order, params.parents, n_children, fitness, params.selection)]
    crossed = rng.random(n_children) < params.crossover_rate
    children = np.where(crossed[:, None], one_point_crossover(rng, mothers, fathers), mothers)
    children = gaussian_mutation(rng, children, params.mutation_rate, params.mutation_sigma)
    return np.concatenate([elites, children])
