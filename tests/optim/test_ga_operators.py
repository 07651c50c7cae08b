import numpy as np
import pytest

from roadevo.optim.ga_operators import (
    GAParams, gaussian_mutation, linear_ranking_probabilities, next_generation, one_point_crossover, rank, select_parents,
)


def test_rank_puts_nonfinite_last_and_is_stable():
    f = np.array([1.0, np.nan, 5.0, np.inf, 5.0, -np.inf, 2.0])
    order = rank(f)
    assert list(order[:4]) == [2, 4, 6, 0]
    assert set(order[4:]) == {1, 3, 5}


def test_nonfinite_is_never_an_elite():
    pop = np.random.default_rng(0).random((60, 243))
    f = np.arange(60, dtype=float)
    f[59] = np.nan
    f[58] = np.inf
    new = next_generation(np.random.default_rng(1), pop, f, GAParams())
    assert np.array_equal(new[:3], pop[[57, 56, 55]])


def test_elites_copied_unchanged_and_shape_kept():
    rng = np.random.default_rng(3)
    pop = rng.random((60, 243))
    f = rng.normal(size=60)
    new = next_generation(np.random.default_rng(4), pop, f, GAParams())
    assert new.shape == pop.shape
    assert np.array_equal(new[:3], pop[np.argsort(-f)[:3]])
    assert new.min() >= 0 and new.max() <= 1


def test_selection_only_from_best_30_and_biased_by_rank():
    order = np.arange(60)[::-1]  # individual 59 is the best
    picks = select_parents(np.random.default_rng(5), order, 30, 200_000)
    assert picks.min() >= 30  # only the best 30 (indices 30..59)
    counts = np.bincount(59 - picks, minlength=30)[:30] / picks.size
    expected = linear_ranking_probabilities(30)
    assert np.allclose(counts, expected, atol=0.003)
    assert counts[0] > 20 * counts[29]


def test_children_come_from_the_best_30_only():
    rng = np.random.default_rng(6)
    pop = np.zeros((60, 243))
    pop[:30] = 1.0  # the best 30 (highest fitness below) carry ones, the rest zeros
    f = np.concatenate([np.full(30, 10.0), np.full(30, -10.0)])
    new = next_generation(rng, pop, f, GAParams(mutation_rate=0.0))
    assert np.all(new == 1.0)


def test_crossover_rate_and_one_point_structure():
    rng = np.random.default_rng(7)
    n = 20000
    pop = np.concatenate([np.zeros((30, 243)), np.ones((30, 243))])
    f = np.concatenate([np.full(30, 1.0), np.full(30, 2.0)])
    # only parents 30..59 breed: make their genes identify the parent
    pop[30:] = np.arange(30, 60)[:, None] / 100
    params = GAParams(population=n + 3, mutation_rate=0.0)
    big_pop = np.concatenate([pop, np.zeros((n + 3 - 60, 243))])
    big_f = np.concatenate([f, np.full(n + 3 - 60, -1e9)])
    children = next_generation(rng, big_pop, big_f, params)[3:]
    mixed = np.array([np.unique(c).size > 1 for c in children])
    # a crossover of two different parents shows two values; same-parent crossovers (p ≈ 1/23) look pure
    assert abs(mixed.mean() - 0.3 * (1 - np.sum(linear_ranking_probabilities(30) ** 2))) < 0.015
    for c in children[mixed][:200]:
        changes = np.flatnonzero(np.diff(c))
        assert changes.size == 1  # exactly one crossover point


def test_one_point_crossover_cut_in_range():
    rng = np.random.default_rng(8)
    a, b = np.zeros((5000, 10)), np.ones((5000, 10))
    c = one_point_crossover(rng, a, b)
    n_first = (c == 0).sum(axis=1)
    assert n_first.min() == 1 and n_first.max() == 9


def test_mutation_rate_sigma_and_clamping():
    rng = np.random.default_rng(9)
    g = np.full((2000, 243), 0.5)
    m = gaussian_mutation(rng, g, 0.05, 0.1)
    changed = m != 0.5
    assert abs(changed.mean() - 0.05) < 0.002
    assert abs(np.std(m[changed] - 0.5) - 0.1) < 0.005
    edge = gaussian_mutation(rng, np.ones((1000, 243)), 1.0, 0.5)
    assert edge.max() == 1.0 and edge.min() >= 0.0 and (edge == 1.0).mean() > 0.4


@pytest.mark.parametrize("seed", [0, 1])
def test_same_seed_same_bits(seed):
    pop = np.random.default_rng(0).random((60, 243))
    f = np.random.default_rng(1).normal(size=60)
    a = next_generation(np.random.default_rng(seed), pop, f, GAParams())
    b = next_generation(np.random.default_rng(seed), pop, f, GAParams())
    assert np.array_equal(a, b)


# --- proportional-above-baseline selection (the lab's roulette, READING.md) -------------------

from roadevo.optim.ga_operators import proportional_above_baseline_probabilities  # noqa: E402


def test_proportional_above_baseline_by_hand():
    """Fitness 10, 7, 4, 4, 1 with 3 parents: baseline = the 4th best = 4, weights 6, 3, 0."""
    p = proportional_above_baseline_probabilities(np.array([10.0, 7.0, 4.0, 4.0, 1.0]), 3)
    assert np.allclose(p, [6 / 9, 3 / 9, 0.0])
    # nothing left out: plain fitness-proportional
    assert np.allclose(proportional_above_baseline_probabilities(np.array([3.0, 1.0]), 2), [0.75, 0.25])
    # a flat top has no usable weights: the caller draws uniformly from the whole population
    assert proportional_above_baseline_probabilities(np.full(6, 250.0), 3) is None


def test_proportional_nonfinite_baseline_and_parents():
    p = proportional_above_baseline_probabilities(np.array([5.0, np.nan, 2.0, np.nan]), 2)
    assert np.allclose(p, [1.0, 0.0])  # baseline NaN -> lowest finite (2); the NaN parent gets nothing


def test_proportional_selection_statistics():
    """One outstanding genotype over a flat population gets most of the children (unlike linear ranking)."""
    rng = np.random.default_rng(11)
    f = np.full(60, 250.0) + rng.normal(0, 1.0, 60)
    f[17] = 600.0
    order = rank(f)
    picks = select_parents(np.random.default_rng(12), order, 30, 200_000, f, "proportional-above-baseline")
    assert set(np.unique(picks)) <= set(order[:30])
    p = proportional_above_baseline_probabilities(f[order], 30)
    counts = np.array([np.mean(picks == order[r]) for r in range(30)])
    assert np.allclose(counts, p, atol=0.003)
    assert counts[0] > 0.5  # the outlier; linear ranking would give the best 30/465 ~ 6.5 %
    linear = select_parents(np.random.default_rng(12), order, 30, 200_000)
    assert abs(np.mean(linear == 17) - 30 / 465) < 0.003


def test_proportional_flat_population_draws_uniformly_from_all():
    f = np.full(60, 250.0)
    picks = select_parents(np.random.default_rng(13), rank(f), 30, 120_000, f, "proportional-above-baseline")
    counts = np.bincount(picks, minlength=60) / picks.size
    assert np.allclose(counts, 1 / 60, atol=0.002)


def test_linear_ranking_is_unchanged_bitwise():
    """'linear-ranking' (the first reading) draws exactly what the GA drew before schemes existed."""
    rng = np.random.default_rng(4)
    pop, f = rng.random((60, 243)), rng.normal(size=60)
    a = next_generation(np.random.default_rng(9), pop, f, GAParams(selection="linear-ranking"))
    order = rank(f)
    r = np.random.default_rng(9)
    p = linear_ranking_probabilities(30)
    mothers = pop[order[r.choice(30, size=57, p=p)]]
    fathers = pop[order[r.choice(30, size=57, p=p)]]
    crossed = r.random(57) < 0.3
    children = np.where(crossed[:, None], one_point_crossover(r, mothers, fathers), mothers)
    children = gaussian_mutation(r, children, 0.05, 0.1)
    assert np.array_equal(a, np.concatenate([pop[order[:3]], children]))


def test_unknown_scheme_is_refused():
    with pytest.raises(ValueError, match="linear-ranking"):
        select_parents(np.random.default_rng(0), np.arange(4), 2, 3, np.arange(4.0), "tournament")
