"""One control step of N user-driven robots in one Numba call: the step both Gymnasium
environments take (the single one with N = 1), so that their observations, rewards and
ends are the same bits.

A step is the engine's own pieces without the CTRNN: clip the action → wheel speeds →
g (equation 6) → differential drive → on-road test → reward, then the observation:
fast sensor (:func:`roadevo.camera.sensor.sense_one`) → noise channel (the engine's
counter formula and amplitude) → clip to [0, 1] → the perception's view of it. The rewards sum to the
engine's trial fitness f_e: each step g / T, and at the episode's end whatever makes the
return equal f_e (equation 5: H · D_a / D_r, η and λ).

Layers: :func:`step_robot` (serial kernel, one robot), :func:`_step_robots` (parallel
driver over the robots in world order, each writing its own rows; :func:`_step_robots_serial`
for one robot), :class:`RobotBatch`
(state arrays, validation).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from roadevo._jit import njit_parallel, njit_serial
from roadevo._random import noise_channel_value_jit, uniform_at
from roadevo.camera.sensor import sense_one
from roadevo.evolution.engine import TrialSettings, _tile_at
from roadevo.evolution.fitness import FitnessParams, trial_fitness_jit, wheel_term_jit
from roadevo.robot.kinematics import RobotParams, differential_drive_jit

RGB, GREY, DYNAMIC = 0, 1, 2
PERCEPTIONS = {"rgb": RGB, "grey": GREY, "dynamic": DYNAMIC}
"""What an observation is. 'rgb': the raw grid (cells, 3). 'grey': each cell's
α R + β G + γ B with α = β = γ = 1/3 (cells,). 'dynamic': the same mix with α, β, γ
chosen by the agent: actions 2-4 are non-negative weights, normalised to sum 1 (1/3
each if all are 0), applied from the observation after that step on (the paper's
dynamic colour perception, with the agent in the CTRNN's place)."""
ACTION_SIZE = {"rgb": 2, "grey": 2, "dynamic": 5}
"""Action components per perception: (M_L, M_R), plus three colour weights for 'dynamic'."""

SKIP, STEP, OBSERVE = 0, 1, 2
"""What the driver does with a robot: leave it as it is, take a step, or only observe
(a robot just placed at the start of an episode: reward 0, no end)."""

# columns of the float64 state of a robot (steps and tile are exact integers in a float64)
X, Y, HEADING, STEPS, WHEEL_SUM, TILE, RETURNED, ALPHA, BETA, GAMMA = range(10)
STATE_COLUMNS = ("x", "y", "heading", "steps", "wheel_sum", "tile", "returned", "alpha", "beta", "gamma")


@njit_serial
def step_robot(action, mode, what, s, world, noise_seed, noise_amplitude, centres, d_ref, noise_channel, max_steps, s_max, track, step_s,
               radius, h_reward, t_norm, eta, lam, texels, road_table, ground_table, texel_m, kx, ky, kw, kcell,
               level_start, sky_tab, raw, obs):
    """One robot: if ``what`` is STEP, act on ``action`` and update its state row ``s`` (see
    the column names); then write its observation into ``obs`` (flat). Returns (reward,
    terminated, truncated). ``centres``, ``d_ref``, ``noise_channel``: its world's; the noise
    channel's draws are U(0.5 − a/2, 0.5 + a/2) for ``noise_amplitude`` a."""
    reward = 0.0
    terminated = False
    truncated = False
    if what == STEP:
        s_left = min(max(action[0], -1.0), 1.0) * s_max
        s_right = min(max(action[1], -1.0), 1.0) * s_max
        g = wheel_term_jit(s_left, s_right, s_max)
        s[WHEEL_SUM] += g
        x, y, heading = differential_drive_jit(s[X], s[Y], s[HEADING], s_left, s_right, track, step_s)
        s[X] = x
        s[Y] = y
        s[HEADING] = heading
        s[STEPS] += 1.0
        now = _tile_at(x, y, centres, radius * radius)
        terminated = now < 0
        if not terminated:
            s[TILE] = now
        truncated = (not terminated) and s[STEPS] >= max_steps
        reward = g / t_norm
        if terminated or truncated:
            ratio = math.hypot(x - centres[0, 0], y - centres[0, 1]) / d_ref
            total = trial_fitness_jit(s[WHEEL_SUM], ratio, s[TILE] == 0.0, terminated, h_reward, t_norm, eta, lam)
            reward = total - s[RETURNED]
        s[RETURNED] += reward
        if mode == DYNAMIC:
            a = min(max(action[2], 0.0), 1.0)
            b = min(max(action[3], 0.0), 1.0)
            c = min(max(action[4], 0.0), 1.0)
            total_weight = a + b + c
            if total_weight > 0.0:
                s[ALPHA] = a / total_weight
                s[BETA] = b / total_weight
                s[GAMMA] = c / total_weight
            else:
                s[ALPHA] = 1.0 / 3.0
                s[BETA] = 1.0 / 3.0
                s[GAMMA] = 1.0 / 3.0
    n_cells = raw.shape[0]
    sense_one(texels, road_table, ground_table, world, s[X], s[Y], s[HEADING], kx, ky, kw, kcell, level_start, texel_m, sky_tab, raw)
    if noise_channel >= 0:  # the engine's draws: counter = step × cells + cell
        base = np.uint64(np.int64(s[STEPS])) * np.uint64(n_cells)
        for c in range(n_cells):
            raw[c, noise_channel] = noise_channel_value_jit(uniform_at(noise_seed, base + np.uint64(c)), noise_amplitude)
    for c in range(n_cells):
        r = min(max(raw[c, 0], 0.0), 1.0)
        g = min(max(raw[c, 1], 0.0), 1.0)
        b = min(max(raw[c, 2], 0.0), 1.0)
        if mode == RGB:
            obs[3 * c] = r
            obs[3 * c + 1] = g
            obs[3 * c + 2] = b
        else:
            obs[c] = s[ALPHA] * r + s[BETA] * g + s[GAMMA] * b
    return reward, terminated, truncated


@njit_serial
def _step_robot_at(i, actions, mode, what, state, world, noise_seed, noise_amplitude, centres_all, tile_start, d_ref, noise_channel, max_steps,
                   s_max, track, step_s, radius, h_reward, t_norm, eta, lam, texels, road_table, ground_table, texel_m,
                   kx, ky, kw, kcell, level_start, sky_tabs, sky_of_world, obs, rewards, terminated, truncated):
    """Robot i of the batch arrays: its world's tables picked out, :func:`step_robot`, its outputs written."""
    if what[i] == SKIP:
        return
    w = world[i]
    sky_tab = sky_tabs[sky_of_world[w]]
    raw = np.empty((sky_tab.shape[1], 3))
    r, te, tr = step_robot(actions[i], mode, what[i], state[i], w, noise_seed[i], noise_amplitude, centres_all[tile_start[w] : tile_start[w + 1]],
                           d_ref[w], noise_channel[w], max_steps, s_max, track, step_s, radius, h_reward, t_norm, eta, lam,
                           texels, road_table, ground_table, texel_m[w], kx, ky, kw, kcell, level_start, sky_tab, raw, obs[i])
    rewards[i] = r
    terminated[i] = te
    truncated[i] = tr


@njit_parallel
def _step_robots(order, *batch):
    """Every robot, in parallel, in the order ``order``; ``batch``: the arguments of :func:`_step_robot_at` after ``i``."""
    for k in numba.prange(order.shape[0]):
        _step_robot_at(order[k], *batch)


@njit_serial
def _step_robots_serial(order, *batch):
    """:func:`_step_robots` without the thread pool, for one robot (a single environment),
    where starting the pool would cost more than the step."""
    for k in range(order.shape[0]):
        _step_robot_at(order[k], *batch)


_TRIAL = TrialSettings()


class RobotBatch:
    """The episode state of N robots and the one Numba call that steps them.

    ``state`` (N, len(STATE_COLUMNS)) float64, ``world`` (N,) the world each robot is in (an
    index into the :class:`roadevo.envs.worlds.Worlds` passed to :meth:`step`), ``noise_seed``
    (N,) uint64. ``obs`` (N, cells × 3 or cells) holds each robot's latest observation.
    """

    def __init__(self, n: int, n_cells: int, perception: str = "rgb", max_steps: int = _TRIAL.max_steps, robot: RobotParams = RobotParams(),
                 fitness: FitnessParams = FitnessParams(), on_road_radius_m: float = _TRIAL.on_road_radius_m,
                 noise_amplitude: float = _TRIAL.noise_amplitude):
        if perception not in PERCEPTIONS:
            raise ValueError(f"unknown perception {perception!r}: expected one of {', '.join(PERCEPTIONS)}")
        if not (isinstance(max_steps, (int, np.integer)) and max_steps >= 1):
            raise ValueError(f"max_steps must be an integer >= 1, got {max_steps!r}")
        self.n, self.perception, self.max_steps = int(n), perception, int(max_steps)
        if not 0.0 <= noise_amplitude <= 1.0:
            raise ValueError(f"noise_amplitude must be in [0, 1], got {noise_amplitude!r}")
        self.robot, self.fitness, self.on_road_radius_m = robot, fitness, float(on_road_radius_m)
        self.noise_amplitude = float(noise_amplitude)
        self.action_size = ACTION_SIZE[perception]
        self.state = np.zeros((self.n, len(STATE_COLUMNS)))
        self.state[:, ALPHA:] = 1.0 / 3.0
        self.world = np.zeros(self.n, np.int64)
        self.noise_seed = np.zeros(self.n, np.uint64)
        self.obs = np.zeros((self.n, n_cells * 3 if perception == "rgb" else n_cells))
        self._no_action = np.zeros((self.n, self.action_size))

    def place(self, i, world: int, start_x: float, start_y: float, heading: float, noise_seed: int) -> None:
        """Start robot(s) ``i`` on an episode: at (start_x, start_y, heading) in ``world``, no steps taken."""
        self.state[i] = 0.0
        self.state[i, X], self.state[i, Y], self.state[i, HEADING] = start_x, start_y, heading
        self.state[i, ALPHA:] = 1.0 / 3.0
        self.world[i] = world
        self.noise_seed[i] = np.uint64(noise_seed)

    def step(self, worlds, what: np.ndarray, actions: np.ndarray | None = None):
        """Step (``what`` = STEP), observe (OBSERVE) or leave (SKIP) each robot in ``worlds``.
        ``actions`` (N, action_size): ignored where ``what`` is not STEP, may be None if none is.
        Returns (rewards, terminated, truncated), zero where a robot was not stepped; ``obs``
        is updated in place for every robot not skipped."""
        what = np.ascontiguousarray(what, np.int8)
        if what.shape != (self.n,):
            raise ValueError(f"what must have shape ({self.n},), got {what.shape}")
        if actions is None:
            if np.any(what == STEP):
                raise ValueError("actions are needed for the robots that step")
            actions = self._no_action
        else:
            actions = np.asarray(actions, dtype=np.float64)
            if actions.shape != (self.n, self.action_size):
                raise ValueError(f"actions must have shape ({self.n}, {self.action_size}) for perception {self.perception!r}, got {actions.shape}")
            if not np.all(np.isfinite(actions[what == STEP])):
                raise ValueError("actions must be finite (no NaN or inf)")
            actions = np.ascontiguousarray(actions)
        rewards = np.zeros(self.n)
        terminated = np.zeros(self.n, np.bool_)
        truncated = np.zeros(self.n, np.bool_)
        sensor = worlds.sensor
        g, m, f, r = sensor.geometry, sensor.maps, self.fitness, self.robot
        # robots in the same world one after another: their map reads share the cache (measured
        # a quarter faster at N = 4096 over 12 worlds); each robot's work is independent of the order
        order = np.argsort(self.world, kind="stable")
        driver = _step_robots if self.n > 1 else _step_robots_serial
        driver(order, actions, PERCEPTIONS[self.perception], what, self.state, self.world, self.noise_seed, self.noise_amplitude, worlds.centres,
               worlds.tile_start, worlds.d_ref, worlds.noise_channel, self.max_steps, r.max_wheel_speed_mm_s, r.track_m,
               r.step_s, self.on_road_radius_m, f.distance_reward, float(f.normaliser_steps), f.first_tile_factor,
               f.stayed_on_road_factor, m.texels, m.road_table, m.ground_table, m.texel_m, g.kernel_x, g.kernel_y,
               g.kernel_weight, g.kernel_cell, g.level_start, sensor.sky_tables, sensor.sky_of_world, self.obs,
               rewards, terminated, truncated)
        return rewards, terminated, truncated
