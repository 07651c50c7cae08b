import math

import numpy as np
import pytest

from roadevo.evaluation.outcomes import format_p_value, run_outcome, running_mean, wilson_interval
from roadevo.trial.fitness import BLIND_DRIVER_CEILING


def _records(mean, best=None):
    best = mean if best is None else best
    return [{"generation": g, "mean_fitness": m, "best_fitness": b} for g, (m, b) in enumerate(zip(mean, best))]


def test_wilson_by_hand():
    lo, hi = wilson_interval(2, 10)  # standard table value: 0.057 .. 0.510
    assert math.isclose(lo, 0.0567, abs_tol=5e-4) and math.isclose(hi, 0.5098, abs_tol=5e-4)
    for n in (1, 2, 3, 10, 20):  # exactly 0 and 1: a bound of 1e-15 past the estimate breaks error bars
        assert wilson_interval(0, n)[0] == 0.0 and wilson_interval(n, n)[1] == 1.0
    assert all(math.isnan(v) for v in wilson_interval(0, 0))


def test_running_mean():
    assert np.allclose(running_mean([1, 2, 3, 4], 2), [1, 1.5, 2.5, 3.5])


def test_blind_run_never_escapes():
    o = run_outcome(_records([280.0] * 300))
    assert not o.escaped and o.escape_generation is None and not o.follower


def test_escape_generation_is_where_the_running_mean_stays_above():
    best = [280.0] * 100 + [800.0] * 200  # 50-gen running mean: (50 - k) 280 + k 800 > 50 * 400 from k = 12
    o = run_outcome(_records([200.0] * 300, best))
    assert o.escaped and not o.follower  # judged by the best, whatever the population mean
    expected = next(g for g in range(300) if np.mean(best[max(0, g - 49): g + 1]) > BLIND_DRIVER_CEILING)
    assert o.escape_generation == expected == 111
    assert run_outcome(_records([200.0] * 300, [280.0] * 100 + [1100.0] * 200)).follower
    # a run that escaped and fell back is not escaped
    assert not run_outcome(_records(best + [280.0] * 100)).escaped


def test_no_records_is_an_error():
    with pytest.raises(ValueError):
        run_outcome([])


def test_rank_sum_test_by_hand():
    from roadevo.evaluation.outcomes import rank_sum_test

    # complete separation of 3 against 3: U = 9, two-sided p = 2 / C(6, 3) = 0.1
    u, p = rank_sum_test([4.0, 5.0, 6.0], [1.0, 2.0, 3.0])
    assert u == 9.0 and math.isclose(p, 0.1)
    u, p = rank_sum_test([1.0, 2.0, 3.0], [4.0, 5.0, 6.0])
    assert u == 0.0 and math.isclose(p, 0.1)
    # interleaved samples: U at the centre, p = 1
    u, p = rank_sum_test([1.0, 4.0], [2.0, 3.0])
    assert u == 2.0 and math.isclose(p, 1.0)
    # 10 against 10, fully separated: p = 2 / C(20, 10)
    assert math.isclose(rank_sum_test(np.arange(10, 20), np.arange(10))[1], 2 / 184756)


def test_rank_sum_null_distribution_is_calibrated():
    """Under the null the test rejects at 5 % in at most ~5 % of draws (exact tests are conservative)."""
    from roadevo.evaluation.outcomes import rank_sum_test

    rng = np.random.default_rng(0)
    rejected = np.mean([rank_sum_test(rng.normal(size=8), rng.normal(size=7))[1] <= 0.05 for _ in range(400)])
    assert 0.01 <= rejected <= 0.075


def test_a_run_solves_all_three_scenes_at_half_of_each_scenes_trials():
    from roadevo.evaluation.outcomes import SOLVED_PCT, solves_all_scenes

    assert SOLVED_PCT == 50.0
    assert solves_all_scenes({1: 50.0, 2: 100.0, 3: 50.0})
    assert not solves_all_scenes({1: 49.3, 2: 100.0, 3: 100.0})  # 37 of 75 trials is not half
    assert not solves_all_scenes({1: 100.0, 2: 100.0})  # untested in a scene: not shown


def test_fisher_exact_test_by_hand():
    from roadevo.evaluation.outcomes import fisher_exact_test

    # 3 of 3 against 0 of 3: only this table and its mirror are as extreme, p = 2 / C(6, 3)
    assert math.isclose(fisher_exact_test(3, 3, 0, 3), 0.1)
    # the paper's 2 of 10 against 0 of 10: P(split 2-0) + P(0-2) = 2 * C(10,2) / C(20,2)
    assert math.isclose(fisher_exact_test(2, 10, 0, 10), 2 * 45 / 190)
    assert math.isclose(fisher_exact_test(1, 10, 1, 10), 1.0)
    with pytest.raises(ValueError):
        fisher_exact_test(4, 3, 0, 3)


def test_p_values_are_never_written_as_zero():
    assert format_p_value(0.0123) == "0.012" and format_p_value(9.8e-05) == "9.8e-05" and format_p_value(0.0) == "0.000"
    assert format_p_value(0.0007, decimals=2) == "7.0e-04" and format_p_value(0.05, decimals=2) == "0.05"


def test_sign_test_by_hand():
    from roadevo.evaluation.outcomes import sign_test

    assert sign_test(4, 0) == 2 / 16  # all four discordant pairs one way: 2 * (1/2)^4
    assert math.isclose(sign_test(5, 1), 2 * (1 + 6) / 64)
    assert sign_test(1, 5) == sign_test(5, 1)
    assert sign_test(3, 3) == 1.0 and sign_test(0, 0) == 1.0
    with pytest.raises(ValueError, match="non-negative"):
        sign_test(-1, 2)
