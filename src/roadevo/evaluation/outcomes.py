"""What a run achieved, from its records alone: did it escape the blind driver, and when.

The blind full-speed driver — the local optimum where most runs of the paper's config stop —
scores 250–330 on the paper's fitness (docs/results.md): it drives straight at S_max until
the road bends away. The rules below judge a run by its *best* individual of each generation,
on that generation's new roads: the population mean depends on the selection scheme (the lab's
roulette keeps a varied population whose mean sits near 200 even when its best follow roads),
the best of each generation does not. These are the rules every campaign summary and results
table uses; they live here, with the rule for a run that solves all three colour scenes (the
blind-driver level and the window are the fitness module's, which the escape-started blend reads too).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from roadevo.trial.fitness import BLIND_DRIVER_CEILING, ESCAPE_WINDOW

FOLLOWER_FITNESS = 1000.0
"""Best fitness, averaged over the last ESCAPE_WINDOW generations, of a run whose best
individuals follow roads in most of the six environments (a blind driver reaches ~330, an
agent that stays on the road for the whole trial ~1200–1300)."""
SOLVED_PCT = 50.0
"""A colour scene counts as solved when an agent succeeds in at least this % of its 75 Test I
trials (15 road shapes × 5 start headings); a run solves all three scenes when its best Test I
agent solves each (issue 10's rule, the paper's "successful runs")."""
PAPER_SOLVED_RUNS = (2, 10)
"""The paper's successful runs: 2 of its 10 evolutionary runs navigate all three road scenes
(ECAL 2013, "Results"); every comparison of a success count with the paper's uses this."""
TEST1_SCENE_COUNT = 3
"""The colour scenes of Test I; an agent tested on fewer has not shown that it solves them all."""


def solves_all_scenes(scene_success_pct: dict[int, float]) -> bool:
    """Whether an agent with these Test I success rates (% by colour scene) solves all three scenes."""
    return len(scene_success_pct) == TEST1_SCENE_COUNT and all(v >= SOLVED_PCT for v in scene_success_pct.values())


@dataclass(frozen=True)
class RunOutcome:
    generations: int
    escaped: bool
    """The best fitness, averaged over the last ESCAPE_WINDOW generations, is above BLIND_DRIVER_CEILING."""
    escape_generation: int | None
    """First generation from which the ESCAPE_WINDOW-generation running mean of the best fitness
    stays above BLIND_DRIVER_CEILING to the end (None: never)."""
    follower: bool
    """The best fitness averaged over the last ESCAPE_WINDOW generations exceeds FOLLOWER_FITNESS."""
    final_mean: float
    """Population mean fitness over the last ESCAPE_WINDOW generations."""
    final_best: float
    """Best fitness over the last ESCAPE_WINDOW generations."""


def running_mean(x: np.ndarray, window: int) -> np.ndarray:
    """Mean of the last ``window`` values at each position (fewer at the start)."""
    x = np.asarray(x, dtype=np.float64)
    c = np.concatenate([[0.0], np.cumsum(x)])
    idx = np.arange(1, x.size + 1)
    lo = np.maximum(idx - window, 0)
    return (c[idx] - c[lo]) / (idx - lo)


def run_outcome(records: list[dict], window: int = ESCAPE_WINDOW) -> RunOutcome:
    """Outcome of one run from its generations.csv rows (``roadevo.evolution.rundir.read_generations``)."""
    if not records:
        raise ValueError("a run with no generations has no outcome")
    mean = np.array([r["mean_fitness"] for r in records])
    best = np.array([r["best_fitness"] for r in records])
    smooth = running_mean(best, window)
    above = smooth > BLIND_DRIVER_CEILING
    escape = None
    if above[-1]:
        below = np.flatnonzero(~above)
        escape = int(records[below[-1] + 1]["generation"]) if below.size else int(records[0]["generation"])
    return RunOutcome(
        generations=len(records), escaped=bool(above[-1]), escape_generation=escape,
        follower=bool(best[-window:].mean() > FOLLOWER_FITNESS),
        final_mean=float(mean[-window:].mean()), final_best=float(best[-window:].mean()),
    )


def wilson_interval(successes: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """95 % Wilson score interval of a proportion successes / n (sensible for small n and 0 or n)."""
    if n <= 0:
        return (math.nan, math.nan)
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    # at 0 or n successes the bound is exactly 0 or 1; the formula's rounding would leave ~1e-15
    return (0.0 if successes == 0 else max(0.0, centre - half), 1.0 if successes == n else min(1.0, centre + half))


def rank_sum_test(a, b) -> tuple[float, float]:
    """Mann–Whitney U of sample ``a`` against ``b`` (U counts the pairs where a's value is larger,
    ties half) and its exact two-sided p-value under the null of exchangeable samples, from the
    distribution of the rank sum over all ways of choosing len(a) of the pooled ranks (exact for
    distinct values; with ties the pooled midranks are used, conservatively rounded to halves)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    n1, n2 = a.size, b.size
    if n1 == 0 or n2 == 0:
        raise ValueError("both samples need at least one value")
    u = float(sum((x > y) + 0.5 * (x == y) for x in a for y in b))
    # number of n1-subsets of ranks 1..N by their sum of (rank - 1): U = that sum minus n1 (n1 - 1) / 2
    n = n1 + n2
    ways = np.zeros((n1 + 1, n1 * n + 1))
    ways[0, 0] = 1.0
    for r in range(n):
        ways[1:, r:] = ways[1:, r:] + ways[:-1, : ways.shape[1] - r]
    counts = ways[n1]
    offset = n1 * (n1 - 1) // 2
    dist = counts[offset : offset + n1 * n2 + 1]  # P(U = k) up to normalisation, k = 0 .. n1 n2
    dist = dist / dist.sum()
    centre = n1 * n2 / 2.0
    extreme = abs(u - centre)
    k = np.arange(dist.size)
    p = float(dist[np.abs(k - centre) >= extreme - 1e-9].sum())
    return u, min(1.0, p)


def fisher_exact_test(k1: int, n1: int, k2: int, n2: int) -> float:
    """Two-sided p-value of Fisher's exact test that k1 of n1 and k2 of n2 come from one
    proportion: the probability, given the total k1 + k2, of every split as unlikely as this one
    (hypergeometric; the usual 'sum of the tables no more probable' rule)."""
    if not (0 <= k1 <= n1 and 0 <= k2 <= n2) or n1 + n2 == 0:
        raise ValueError(f"counts {k1} of {n1} and {k2} of {n2} are not proportions")
    k = k1 + k2
    total = math.comb(n1 + n2, k)

    def prob(x: int) -> float:
        return math.comb(n1, x) * math.comb(n2, k - x) / total

    observed = prob(k1)
    splits = range(max(0, k - n2), min(k, n1) + 1)
    return min(1.0, sum(prob(x) for x in splits if prob(x) <= observed * (1 + 1e-9)))


def sign_test(wins: int, losses: int) -> float:
    """Two-sided exact p-value that paired outcomes favour either side alike: the binomial
    probability, at one half, of a split of the ``wins + losses`` discordant pairs at least as
    uneven as this one (ties left out). On pairs of runs that do or do not solve, McNemar's
    exact test; on paired scores, the sign test. 1 when there is no discordant pair."""
    if wins < 0 or losses < 0:
        raise ValueError(f"counts {wins} and {losses} must be non-negative")
    n = wins + losses
    if n == 0:
        return 1.0
    tail = sum(math.comb(n, k) for k in range(min(wins, losses) + 1)) / 2 ** n
    return min(1.0, 2 * tail)


def format_p_value(p: float, decimals: int = 3) -> str:
    """A p-value to ``decimals`` decimals, or in full (9.8e-05) where that would read 0.000."""
    return f"{p:.1e}" if 0 < p < 10 ** -decimals else f"{p:.{decimals}f}"
