"""One control step of N user-driven robots in one Numba call: the step both Gymnasium
environments take (the single one with N = 1), so that their observations, rewards and
ends are the same bits.

A step is the engine's own pieces without the CTRNN: clip the action → wheel speeds →
g (equation 6) → differential drive → on-road test → reward, then the observation:
fast sensor (:func:`roadevo.camera.sensor.sense_one`) → noise channel (the engine's
counter formula and amplitude) → clip to [0, 1] → the colour space's components (when not
RGB; the engine's transform) → the perception's view of it (with the reversal option,
1 − v while the agent's reversal output is above the reversal neuron's threshold). The rewards sum to the
engine's trial fitness f_e: each step g / T, and at the episode's end whatever makes the
return equal f_e (equation 5: H · D_a / D_r, η and λ).

Layers: :func:`step_robot` (serial kernel, one robot), :func:`_step_robots` (parallel
driver over the robots in world order, each writing its own rows; :func:`_step_robots_serial`
for one robot), :class:`RobotBatch`
(state arrays, validation).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

from roadevo._jit import njit_parallel, njit_serial
from roadevo._random import noise_channel_value_jit, uniform_at
from roadevo.camera.colour_space import CAMERA_COLOUR_SPACE, DEFAULT_COLOUR_SPACE, colour_space_map
from roadevo.camera.sensor import SensorTables, sense_one
from roadevo.controller.ctrnn import REVERSAL_THRESHOLD
from roadevo.envs.worlds import WorldTables
from roadevo.robot.kinematics import RobotParams, differential_drive_jit
from roadevo.scene.world_map import WorldMaps
from roadevo.trial.engine import SCALAR_FIELDS, TrialSettings, _tile_at, _to_components, scalar_values
from roadevo.trial.fitness import FitnessParams, trial_fitness_jit, wheel_term_jit

RGB, GREY, DYNAMIC = 0, 1, 2
PERCEPTIONS = {"rgb": RGB, "grey": GREY, "dynamic": DYNAMIC}
"""What an observation is. 'rgb': the raw grid (cells, 3). 'grey': each cell's
α R + β G + γ B with α = β = γ = 1/3 (cells,). 'dynamic': the same mix with α, β, γ
chosen by the agent: actions 2-4 are non-negative weights, normalised to sum 1 (1/3
each if all are 0), applied from the observation after that step on (the paper's
dynamic colour perception, with the agent in the CTRNN's place)."""
ACTION_LEFT, ACTION_RIGHT, ACTION_ALPHA, ACTION_BETA, ACTION_GAMMA, ACTION_REVERSE = range(6)
"""Action components: (M_L, M_R), then for 'dynamic' the three colour weights, then with the
reversal option the reversal output (the paper's proposed reversal neuron, in the CTRNN's place)."""
ACTION_SIZE = {"rgb": ACTION_RIGHT + 1, "grey": ACTION_RIGHT + 1, "dynamic": ACTION_GAMMA + 1}
"""Action components per perception, without the reversal option."""


def action_size(perception: str, reversal: bool = False) -> int:
    """Action components of a perception, one more with the reversal option."""
    return ACTION_SIZE[perception] + (1 if reversal else 0)


def check_reversal(perception: str, reversal) -> None:
    """The reversal option is a bool, and only for 'dynamic' (it reverses the mixed values, as
    the engine's reversal neuron does, and is chosen with the weights at every step)."""
    if not isinstance(reversal, (bool, np.bool_)):
        raise ValueError(f"reversal must be True or False, got {reversal!r}")
    if reversal and perception != "dynamic":
        raise ValueError(f"reversal needs perception 'dynamic' (it reverses the mixed sensor values), got {perception!r}")

SKIP, STEP, OBSERVE = 0, 1, 2
"""What the driver does with a robot: leave it as it is, take a step, or only observe
(a robot just placed at the start of an episode: reward 0, no end)."""

# columns of the float64 state of a robot (steps and tile are exact integers in a float64)
X, Y, HEADING, STEPS, WHEEL_SUM, TILE, RETURNED, ALPHA, BETA, GAMMA, REVERSED = range(11)
STATE_COLUMNS = ("x", "y", "heading", "steps", "wheel_sum", "tile", "returned", "alpha", "beta", "gamma", "reversed")


StepScalars = NamedTuple("StepScalars", [("mode", int), ("reversal", bool), *SCALAR_FIELDS, ("colour_transform", bool),
                                         ("colour_matrix", np.ndarray), ("colour_offset", np.ndarray)])
StepScalars.__doc__ = """What every robot of one step call shares, as the kernels take it (by name): ``mode``
(a value of ``PERCEPTIONS``), ``reversal`` (the action's last component reverses the mixed
values: 1 − v while it is above the reversal neuron's threshold), the engine's :data:`roadevo.trial.engine.SCALAR_FIELDS`, and the
colour space as the engine takes it: ``colour_transform`` (not RGB), ``colour_matrix``, ``colour_offset``."""


class RobotArrays(NamedTuple):
    """Per robot i: its action, what to do (SKIP, STEP, OBSERVE), state row, world, noise seed,
    and where its observation, reward and ends are written."""

    actions: np.ndarray
    what: np.ndarray
    state: np.ndarray
    world: np.ndarray
    noise_seed: np.ndarray
    obs: np.ndarray
    rewards: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray


@njit_serial
def step_robot(action, what, s, w, noise_seed, step, worlds, maps, tables, raw, obs):
    """One robot in world ``w``: if ``what`` is STEP, act on ``action`` and update its state row
    ``s`` (see the column names); then write its observation into ``obs`` (flat). Returns
    (reward, terminated, truncated). ``step``: the :class:`StepScalars`; ``worlds``: the
    :class:`roadevo.envs.worlds.WorldTables`; ``maps``, ``tables``: the sensor's world maps and
    tables; ``raw`` (cells, 3): scratch. The noise channel's draws are U(0.5 − a/2, 0.5 + a/2)
    for ``step.noise_amplitude`` a."""
    centres = worlds.centres[worlds.tile_start[w] : worlds.tile_start[w + 1]]
    noise_channel = worlds.noise_channel[w]
    mode, s_max = step.mode, step.s_max
    reward = 0.0
    terminated = False
    truncated = False
    if what == STEP:
        s_left = min(max(action[ACTION_LEFT], -1.0), 1.0) * s_max
        s_right = min(max(action[ACTION_RIGHT], -1.0), 1.0) * s_max
        g = wheel_term_jit(s_left, s_right, s_max)
        s[WHEEL_SUM] += g
        x, y, heading = differential_drive_jit(s[X], s[Y], s[HEADING], s_left, s_right, step.track, step.step_s)
        s[X] = x
        s[Y] = y
        s[HEADING] = heading
        s[STEPS] += 1.0
        now = _tile_at(x, y, centres, step.radius * step.radius)
        terminated = now < 0
        if not terminated:
            s[TILE] = now
        truncated = (not terminated) and s[STEPS] >= step.max_steps
        reward = g / step.t_norm
        if terminated or truncated:
            ratio = math.hypot(x - centres[0, 0], y - centres[0, 1]) / worlds.d_ref[w]
            total = trial_fitness_jit(s[WHEEL_SUM], ratio, s[TILE] == 0.0, terminated, step.h_reward, step.t_norm, step.eta, step.lam)
            reward = total - s[RETURNED]
        s[RETURNED] += reward
        if mode == DYNAMIC:
            a = min(max(action[ACTION_ALPHA], 0.0), 1.0)
            b = min(max(action[ACTION_BETA], 0.0), 1.0)
            c = min(max(action[ACTION_GAMMA], 0.0), 1.0)
            total_weight = a + b + c
            if total_weight > 0.0:
                s[ALPHA] = a / total_weight
                s[BETA] = b / total_weight
                s[GAMMA] = c / total_weight
            else:
                s[ALPHA] = 1.0 / 3.0
                s[BETA] = 1.0 / 3.0
                s[GAMMA] = 1.0 / 3.0
            if step.reversal:
                s[REVERSED] = 1.0 if action[ACTION_REVERSE] > REVERSAL_THRESHOLD else 0.0
    n_cells = raw.shape[0]
    sense_one(maps, tables, w, s[X], s[Y], s[HEADING], raw)
    if noise_channel >= 0:  # the engine's draws: counter = step × cells + cell
        base = np.uint64(np.int64(s[STEPS])) * np.uint64(n_cells)
        for c in range(n_cells):
            raw[c, noise_channel] = noise_channel_value_jit(uniform_at(noise_seed, base + np.uint64(c)), step.noise_amplitude)
    for c in range(n_cells):
        for k in range(3):
            raw[c, k] = min(max(raw[c, k], 0.0), 1.0)
    if step.colour_transform:
        _to_components(raw, step.colour_matrix, step.colour_offset)
    for c in range(n_cells):
        r, g, b = raw[c, 0], raw[c, 1], raw[c, 2]
        if mode == RGB:
            obs[3 * c] = r
            obs[3 * c + 1] = g
            obs[3 * c + 2] = b
        else:
            value = s[ALPHA] * r + s[BETA] * g + s[GAMMA] * b
            obs[c] = 1.0 - value if s[REVERSED] != 0.0 else value
    return reward, terminated, truncated


@njit_serial
def _step_robot_at(i, robots, step, worlds, maps, tables):
    """Robot i of the :class:`RobotArrays` ``robots``: :func:`step_robot`, its outputs written."""
    if robots.what[i] == SKIP:
        return
    raw = np.empty((tables.sky_tabs.shape[2], 3))
    r, te, tr = step_robot(robots.actions[i], robots.what[i], robots.state[i], robots.world[i], robots.noise_seed[i], step, worlds,
                           maps, tables, raw, robots.obs[i])
    robots.rewards[i] = r
    robots.terminated[i] = te
    robots.truncated[i] = tr


@njit_parallel
def _step_robots(order, robot_fields, step_fields, world_fields, map_fields, table_fields):
    """Every robot, in parallel, in the order ``order``. The bundles come as plain tuples of
    their fields (see :meth:`RobotBatch.step`) and are named here, at no cost in compiled code."""
    robots, step, worlds = RobotArrays(*robot_fields), StepScalars(*step_fields), WorldTables(*world_fields)
    maps, tables = WorldMaps(*map_fields), SensorTables(*table_fields)
    for k in numba.prange(order.shape[0]):
        _step_robot_at(order[k], robots, step, worlds, maps, tables)


@njit_serial
def _step_robots_serial(order, robot_fields, step_fields, world_fields, map_fields, table_fields):
    """:func:`_step_robots` without the thread pool, for one robot (a single environment),
    where starting the pool would cost more than the step."""
    robots, step, worlds = RobotArrays(*robot_fields), StepScalars(*step_fields), WorldTables(*world_fields)
    maps, tables = WorldMaps(*map_fields), SensorTables(*table_fields)
    for k in range(order.shape[0]):
        _step_robot_at(order[k], robots, step, worlds, maps, tables)


_TRIAL = TrialSettings()


class RobotBatch:
    """The episode state of N robots and the one Numba call that steps them.

    ``state`` (N, len(STATE_COLUMNS)) float64, ``world`` (N,) the world each robot is in (an
    index into the :class:`roadevo.envs.worlds.Worlds` passed to :meth:`step`), ``noise_seed``
    (N,) uint64. ``obs`` (N, cells × 3 or cells) holds each robot's latest observation.
    """

    def __init__(self, n: int, n_cells: int, perception: str = "rgb", max_steps: int = _TRIAL.max_steps, robot: RobotParams = RobotParams(),
                 fitness: FitnessParams = FitnessParams(), on_road_radius_m: float = _TRIAL.on_road_radius_m,
                 noise_amplitude: float = _TRIAL.noise_amplitude, colour_space: str = DEFAULT_COLOUR_SPACE,
                 reversal: bool = False):
        if perception not in PERCEPTIONS:
            raise ValueError(f"unknown perception {perception!r}: expected one of {', '.join(PERCEPTIONS)}")
        check_reversal(perception, reversal)
        if not (isinstance(max_steps, (int, np.integer)) and max_steps >= 1):
            raise ValueError(f"max_steps must be an integer >= 1, got {max_steps!r}")
        self.n, self.perception, self.max_steps = int(n), perception, int(max_steps)
        if not 0.0 <= noise_amplitude <= 1.0:
            raise ValueError(f"noise_amplitude must be in [0, 1], got {noise_amplitude!r}")
        self.robot, self.fitness, self.on_road_radius_m = robot, fitness, float(on_road_radius_m)
        self.noise_amplitude = float(noise_amplitude)
        self.reversal = bool(reversal)
        self.action_size = action_size(perception, self.reversal)
        self.state = np.zeros((self.n, len(STATE_COLUMNS)))
        self.state[:, ALPHA : GAMMA + 1] = 1.0 / 3.0
        self.world = np.zeros(self.n, np.int64)
        self.noise_seed = np.zeros(self.n, np.uint64)
        self.obs = np.zeros((self.n, n_cells * 3 if perception == "rgb" else n_cells))
        self._no_action = np.zeros((self.n, self.action_size))
        matrix, offset = colour_space_map(colour_space)  # an unknown space is refused here
        step = StepScalars(mode=PERCEPTIONS[perception], reversal=self.reversal,
                           **scalar_values(robot, fitness, self.on_road_radius_m, self.noise_amplitude, self.max_steps),
                           colour_transform=colour_space != CAMERA_COLOUR_SPACE, colour_matrix=matrix, colour_offset=offset)
        self._step = tuple(step)

    def place(self, i, world: int, start_x: float, start_y: float, heading: float, noise_seed: int) -> None:
        """Start robot(s) ``i`` on an episode: at (start_x, start_y, heading) in ``world``, no steps taken."""
        self.state[i] = 0.0
        self.state[i, X], self.state[i, Y], self.state[i, HEADING] = start_x, start_y, heading
        self.state[i, ALPHA : GAMMA + 1] = 1.0 / 3.0  # and not reversed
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
        robots = RobotArrays(actions, what, self.state, self.world, self.noise_seed, self.obs, rewards, terminated, truncated)
        # robots in the same world one after another: their map reads share the cache (measured
        # a quarter faster at N = 4096 over 12 worlds); each robot's work is independent of the order
        order = np.argsort(self.world, kind="stable")
        driver = _step_robots if self.n > 1 else _step_robots_serial
        # the bundles go in as plain tuples: Numba types a NamedTuple argument in Python on every
        # call (15 µs more for these five, a tenth of a single environment's step), a plain tuple in C
        driver(order, tuple(robots), self._step, tuple(worlds.tables), tuple(worlds.sensor.maps), tuple(worlds.sensor.tables))
        return rewards, terminated, truncated
