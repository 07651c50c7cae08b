"""The paper's fitness function, equations 4-6. Higher is better.

    F   = (1/E) Σ_e f_e                                             (4)
    f_e = η λ ( (1/T) Σ_{t ≤ T'} g(S_l, S_r, t) + H · D_a / D_r )   (5)
    g   = (S_l + S_r) (1 − sqrt(|S_l − S_r| / (2 S_max)))           (6)

η = 0.5 if the robot is still on the first tile at the end of the trial, λ = 1.2 if
it never left the road; T = 180 even when the trial stopped early (T' < T).
Like the kinematics, each function is plain Python compiled a second time by Numba.

Beyond the paper, :func:`genome_fitness` can blend F with the mean of the genome's worst
scene (``FitnessParams.worst_scene_weight``, from ``worst_scene_from_generation`` on, or from
the run's escape from the blind driver: :func:`blend_start`); at weight 0 it is equation 4 exactly.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np

from roadevo._jit import SERIAL

BLIND_DRIVER_CEILING = 400.0
"""Best fitness, averaged over ESCAPE_WINDOW generations, above which a run's best individuals
are no longer blind drivers (the recorded blind runs average 251–320 over their last 100
generations)."""
ESCAPE_WINDOW = 50
"""Generations over which the best fitness is averaged for the escape and follower rules."""
NONFINITE_TRIAL_FITNESS = -1000.0
"""Score of a trial whose network produced a non-finite value: below any attainable
f_e (the least is λ·(−2·S_max) = −720 for S_max = 300), so such a genome ranks last."""


@dataclass(frozen=True)
class FitnessParams:
    """Constants of equations 4-6 (paper values)."""

    distance_reward: float = 1000.0
    """H: weight of the straight-line distance term D_a / D_r."""
    normaliser_steps: int = 180
    """T in 1/T Σ g: the maximum trial length, used even when a trial stops early."""
    first_tile_factor: float = 0.5
    """η when the robot is still on the first tile at the end of the trial."""
    stayed_on_road_factor: float = 1.2
    """λ when the robot never left the road."""
    worst_scene_weight: float = 0.0
    """w in [0, 1] of F' = (1 − w) F + w min_s F_s, where F_s is the genome's mean over the
    trials in scene s (beyond the paper; 0 is equation 4). Above 0, a genome that fails one
    scene ranks below one that does as well on average in all of them: a mix of colours fixed
    for life can follow roads in at most two of the three scenes."""
    worst_scene_from_generation: int = 0
    """First generation ranked by the blend of ``worst_scene_weight``; the generations before it
    are ranked by equation 4, so that a run can first leave the blind driver, which a genome
    following roads in one scene only rarely beats on its worst scene. With a blend, Test I
    takes its top generations from this one on (best fitnesses are comparable there only)."""
    worst_scene_after_escape: bool = False
    """Start the blend only once the run has left the blind driver: from the generation after
    the first whose best fitness, averaged over the last ESCAPE_WINDOW (50) generations, is
    above BLIND_DRIVER_CEILING (400), and not before ``worst_scene_from_generation``
    (:func:`blend_start`). A run that never escapes is ranked by equation 4 throughout. The
    start is a function of the run's own records, read again by Test I."""


def wheel_term(s_left, s_right, s_max):
    """g of equation 6, per time step (wheel speeds in mm/s)."""
    return (s_left + s_right) * (1.0 - math.sqrt(abs(s_left - s_right) / (2.0 * s_max)))


def trial_fitness(sum_wheel_term, distance_ratio, on_first_tile, left_road, distance_reward, normaliser_steps, first_tile_factor, stayed_on_road_factor):
    """f_e of equation 5."""
    eta = first_tile_factor if on_first_tile else 1.0
    lam = 1.0 if left_road else stayed_on_road_factor
    return eta * lam * (sum_wheel_term / normaliser_steps + distance_reward * distance_ratio)


def blend_start(fitness: FitnessParams, best_fitness: Sequence[float] = ()) -> int | None:
    """The first generation ranked by the worst-scene blend, given the best fitness of the run's
    generations recorded so far (0, 1, ...; only ``worst_scene_after_escape`` reads them), or
    None when no generation is: no blend, or a run that has not yet escaped. The escape is
    found among generations ranked by equation 4 alone (the blend starts after it), so the
    answer is the same from any longer record of the same run."""
    if fitness.worst_scene_weight == 0.0:
        return None
    if not fitness.worst_scene_after_escape:
        return fitness.worst_scene_from_generation
    best = np.asarray(best_fitness, dtype=np.float64)
    if best.size < ESCAPE_WINDOW:
        return None
    # each window's mean from its own 50 values: the same bits whatever the record's length
    window_means = np.lib.stride_tricks.sliding_window_view(best, ESCAPE_WINDOW).mean(axis=1)
    above = np.flatnonzero(window_means > BLIND_DRIVER_CEILING)
    if not above.size:
        return None
    return max(fitness.worst_scene_from_generation, int(above[0]) + ESCAPE_WINDOW)


def worst_scene_weight_at(fitness: FitnessParams, generation: int, best_fitness: Sequence[float] = ()) -> float:
    """The worst-scene weight that ranks ``generation``: 0 before the blend's start
    (:func:`blend_start`, from the best fitness of the generations before this one, of
    ``best_fitness``)."""
    start = blend_start(fitness, best_fitness[:generation])
    return fitness.worst_scene_weight if start is not None and generation >= start else 0.0


def final_ranking_from(fitness: FitnessParams, best_fitness: Sequence[float] = ()) -> int:
    """The first generation ranked as the run's last one is: the blend's first when the run has
    a blend (:func:`blend_start`, from the run's recorded ``best_fitness``), else 0. Best
    fitnesses are comparable from there on only (F' ≤ F), so Test I chooses its generations
    among these."""
    start = blend_start(fitness, best_fitness)
    return 0 if start is None else start


def genome_fitness(trial_fitness: np.ndarray, scene_of_trial, worst_scene_weight: float) -> np.ndarray:
    """The fitness evolution ranks by, (genomes,), from each trial's f_e, (genomes, trials):
    F of equation 4 blended with the worst scene's mean by ``worst_scene_weight``
    (:attr:`FitnessParams.worst_scene_weight`). ``scene_of_trial``: each trial's scene, any
    hashable labels, one per column. Higher is better; a non-finite f_e makes F' non-finite."""
    trial_fitness = np.asarray(trial_fitness, dtype=np.float64)
    labels = list(scene_of_trial)
    if trial_fitness.ndim != 2 or len(labels) != trial_fitness.shape[1]:
        raise ValueError(f"trial fitness of shape {trial_fitness.shape} needs one scene per column, got {len(labels)}")
    if not 0.0 <= worst_scene_weight <= 1.0:
        raise ValueError(f"worst_scene_weight = {worst_scene_weight!r} must lie in [0, 1]")
    mean = trial_fitness.mean(axis=1)
    if worst_scene_weight == 0.0:
        return mean  # equation 4 to the bit, as every run before this option was ranked
    scene_means = np.stack([trial_fitness[:, [j for j, s in enumerate(labels) if s == scene]].mean(axis=1)
                            for scene in dict.fromkeys(labels)], axis=1)
    return (1.0 - worst_scene_weight) * mean + worst_scene_weight * scene_means.min(axis=1)


wheel_term_jit = numba.njit(inline="always", **SERIAL)(wheel_term)
trial_fitness_jit = numba.njit(inline="always", **SERIAL)(trial_fitness)
