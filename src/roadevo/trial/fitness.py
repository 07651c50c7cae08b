"""The paper's fitness function, equations 4-6. Higher is better.

    F   = (1/E) Σ_e f_e                                             (4)
    f_e = η λ ( (1/T) Σ_{t ≤ T'} g(S_l, S_r, t) + H · D_a / D_r )   (5)
    g   = (S_l + S_r) (1 − sqrt(|S_l − S_r| / (2 S_max)))           (6)

η = 0.5 if the robot is still on the first tile at the end of the trial, λ = 1.2 if
it never left the road; T = 180 even when the trial stopped early (T' < T).
Like the kinematics, each function is plain Python compiled a second time by Numba.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba

from roadevo._jit import SERIAL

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


def wheel_term(s_left, s_right, s_max):
    """g of equation 6, per time step (wheel speeds in mm/s)."""
    return (s_left + s_right) * (1.0 - math.sqrt(abs(s_left - s_right) / (2.0 * s_max)))


def trial_fitness(sum_wheel_term, distance_ratio, on_first_tile, left_road, distance_reward, normaliser_steps, first_tile_factor, stayed_on_road_factor):
    """f_e of equation 5."""
    eta = first_tile_factor if on_first_tile else 1.0
    lam = 1.0 if left_road else stayed_on_road_factor
    return eta * lam * (sum_wheel_term / normaliser_steps + distance_reward * distance_ratio)


wheel_term_jit = numba.njit(inline="always", **SERIAL)(wheel_term)
trial_fitness_jit = numba.njit(inline="always", **SERIAL)(trial_fitness)
