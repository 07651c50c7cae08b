"""The batched trial engine: every trial of a generation in one parallel Numba call.

Per step and robot it fuses: fast sensor → noise channel → colour space (when not RGB)
→ colour mixing (→ reversal, with the reversal neuron) → CTRNN Euler step → motors → kinematics → on-road check → fitness terms. A trial that has
ended costs nothing more. Trials are independent and their noise is a pure function
of (environment seed, step, cell), so results are bit-identical on any number of
threads.

Layers: :func:`run_trial` (serial kernel, one robot), :func:`_run_trials` (parallel
driver over trials, disjoint writes), :class:`TrialEngine` (validation, world maps,
result arrays). :mod:`roadevo.evaluation.oracle` holds the slow NumPy twin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numba
import numpy as np

from roadevo._jit import njit_parallel, njit_serial
from roadevo._random import noise_channel_value_jit, uniform_at
from roadevo.camera.camera import Camera
from roadevo.camera.colour_space import CAMERA_COLOUR_SPACE, DEFAULT_COLOUR_SPACE, colour_space_map
from roadevo.camera.sensor import PRESETS, FastSensor, build_sensor_maps, sense_one
from roadevo.controller.ctrnn import (
    BIAS_HIDDEN_START, BIAS_INPUT, BIAS_OUTPUT, GAIN, LEFT_MINUS, LEFT_PLUS, N_HIDDEN, N_INPUTS, N_OUTPUTS, OUT_ALPHA,
    OUT_BETA, OUT_GAMMA, REVERSAL_THRESHOLD, RIGHT_MINUS, RIGHT_PLUS, TAU_START, W_HH_START, W_IN_START, W_OUT_START,
    W_REVERSAL_START, GeneRanges, decode_batch, genome_length,
)
from roadevo.robot.kinematics import RobotParams, differential_drive_jit
from roadevo.scene.road import GOAL_TILES_FROM_END, ON_ROAD_RADIUS_M, Road
from roadevo.scene.scenes import Scene
from roadevo.scene.world_map import MapBuffer
from roadevo.trial.fitness import NONFINITE_TRIAL_FITNESS, FitnessParams, trial_fitness_jit, wheel_term_jit

TRACE_STATE = ("t", "x", "y", "heading", "s_left", "s_right", "alpha", "beta", "gamma", "on_road", "tile", "reversed")
TRACE_COLUMNS = TRACE_STATE + tuple(f"sensor_{i}" for i in range(N_INPUTS))
"""Columns of a per-step trace: the state after step t, the wheel speeds (mm/s), colour
weights and sensor reversal (1 while the reversal neuron reversed the sensor values, else 0)
used in it, and the 25 sensor values it saw (mixed, and reversed when it was)."""
(TRACE_T, TRACE_X, TRACE_Y, TRACE_HEADING, TRACE_S_LEFT, TRACE_S_RIGHT, TRACE_ALPHA, TRACE_BETA, TRACE_GAMMA, TRACE_ON_ROAD, TRACE_TILE,
 TRACE_REVERSED) = range(len(TRACE_STATE))
TRACE_SENSOR = len(TRACE_STATE)
"""Trace column indices (the kernel writes them by name); ``TRACE_SENSOR + c`` is sensor c."""

RESULT_SLOTS = ("fitness", "steps", "left_road", "tiles_reached", "last_tile", "distance_ratio", "wheel_sum", "nonfinite", "x", "y", "heading")
"""What :func:`run_trial` writes per trial, one float64 each (counts and flags exactly)."""
(R_FITNESS, R_STEPS, R_LEFT_ROAD, R_TILES_REACHED, R_LAST_TILE, R_DISTANCE_RATIO, R_WHEEL_SUM, R_NONFINITE,
 R_X, R_Y, R_HEADING) = range(len(RESULT_SLOTS))
N_RESULTS = len(RESULT_SLOTS)


@dataclass(frozen=True, eq=False)
class Environment:
    """One trial setting: a scene, a road, the start heading and the noise seed."""

    scene: Scene
    road: Road
    start_heading: float
    """World heading at the start, radians (the robot starts on the first tile's centre)."""
    noise_seed: int
    """Seed of the noise channel's draws (shared by every robot facing this environment)."""


@dataclass(frozen=True)
class TrialSettings:
    """Fixed settings of a trial."""

    max_steps: int = 180
    """Steps before a trial ends if the robot stays on the road (paper: 180)."""
    robot: RobotParams = field(default_factory=RobotParams)
    fitness: FitnessParams = field(default_factory=FitnessParams)
    genes: GeneRanges = field(default_factory=GeneRanges)
    on_road_radius_m: float = ON_ROAD_RADIUS_M
    """Radius of the tile circles of the on-road check."""
    stop_at_penultimate: bool = False
    """End a trial once the robot reaches the penultimate tile (post-evaluation's success)."""
    sensor_preset: str = "standard"
    """Fast-sensor fidelity preset (see ``roadevo.camera.sensor.PRESETS``)."""
    perception: str = "dynamic"
    """'dynamic' (α, β, γ from the network every step), 'grey' (1/3 each) or 'fixed'
    (the network's initial α, β, γ, set by its genes, held for the whole trial)."""
    noise_amplitude: float = 1.0
    """The noise channel's draws are U(0.5 − a/2, 0.5 + a/2) (1: U(0, 1))."""
    colour_space: str = DEFAULT_COLOUR_SPACE
    """The components α, β, γ weight (:mod:`roadevo.camera.colour_space`): 'rgb' (the paper),
    'ycbcr' or 'opponent'."""
    reversal_neuron: bool = False
    """Networks have the reversal neuron (:mod:`roadevo.controller.ctrnn`; genomes of 249 genes).
    It follows the perception mode: updated every step when 'dynamic', else held at its start."""

    @property
    def n_genes(self) -> int:
        """The genome length these trials take."""
        return genome_length(self.reversal_neuron)


DYNAMIC, GREY, FIXED = 0, 1, 2
PERCEPTION_MODES = {"dynamic": DYNAMIC, "grey": GREY, "fixed": FIXED}


SCALAR_FIELDS = (
    ("max_steps", int),
    ("s_max", float),
    ("track", float),
    ("step_s", float),
    ("radius", float),
    ("h_reward", float),
    ("t_norm", float),
    ("eta", float),
    ("lam", float),
    ("noise_amplitude", float),
)
"""The scalars of a robot's step that the engine's kernels (:class:`TrialScalars`) and the
Gymnasium step (:class:`roadevo.envs.kernels.StepScalars`) both take, by name: the steps of a
trial; the largest wheel speed S_max (mm/s), the wheel track and the step (s); the on-road
radius of a tile circle (m); the fitness constants H, T, η and λ; the noise amplitude."""


def scalar_values(robot: RobotParams, fitness: FitnessParams, on_road_radius_m: float, noise_amplitude: float,
                  max_steps: int) -> dict:
    """The :data:`SCALAR_FIELDS` by name, typed as the kernels take them."""
    return dict(max_steps=int(max_steps), s_max=float(robot.max_wheel_speed_mm_s), track=float(robot.track_m),
                step_s=float(robot.step_s), radius=float(on_road_radius_m), h_reward=float(fitness.distance_reward),
                t_norm=float(fitness.normaliser_steps), eta=float(fitness.first_tile_factor),
                lam=float(fitness.stayed_on_road_factor), noise_amplitude=float(noise_amplitude))


TrialScalars = NamedTuple("TrialScalars", [*SCALAR_FIELDS, ("perception", int), ("stop_at_penultimate", bool), ("reversal", bool),
                                           ("colour_transform", bool), ("colour_matrix", np.ndarray), ("colour_offset", np.ndarray)])
TrialScalars.__doc__ = """What every trial of one engine call shares, as the kernels take it (by name): the
:data:`SCALAR_FIELDS`, then ``perception`` (a value of ``PERCEPTION_MODES``), ``stop_at_penultimate``,
``reversal`` (the networks have the reversal neuron), and the colour space: ``colour_transform``
(not RGB), its ``colour_matrix`` (3, 3) and ``colour_offset`` (3,)."""


def trial_scalars(s: TrialSettings, max_steps: int) -> TrialScalars:
    """The :class:`TrialScalars` of trials of ``max_steps`` steps under the settings ``s``."""
    matrix, offset = colour_space_map(s.colour_space)
    return TrialScalars(**scalar_values(s.robot, s.fitness, s.on_road_radius_m, s.noise_amplitude, max_steps),
                        perception=PERCEPTION_MODES[s.perception], stop_at_penultimate=bool(s.stop_at_penultimate),
                        reversal=bool(s.reversal_neuron), colour_transform=s.colour_space != CAMERA_COLOUR_SPACE,
                        colour_matrix=matrix, colour_offset=offset)


class EnvironmentTables(NamedTuple):
    """Per environment e: its start pose ``starts[e]`` (x, y, heading), noise seed and channel,
    tile centres ``centres[tile_start[e]:tile_start[e + 1]]``, D_r and world map index."""

    starts: np.ndarray
    noise_seeds: np.ndarray
    noise_channels: np.ndarray
    centres: np.ndarray
    tile_start: np.ndarray
    d_ref: np.ndarray
    world_of_env: np.ndarray


@dataclass(frozen=True)
class TrialResults:
    """Outcome of each trial, arrays of shape (genomes, environments)."""

    fitness: np.ndarray
    steps: np.ndarray
    left_road: np.ndarray
    tiles_reached: np.ndarray
    """Highest tile index the robot's centre was ever on."""
    last_tile: np.ndarray
    """Tile the robot was on at its last on-road step."""
    distance_ratio: np.ndarray
    """D_a / D_r."""
    wheel_sum: np.ndarray
    """Σ g over the steps taken (before dividing by T)."""
    nonfinite: np.ndarray
    final_pose: np.ndarray
    """(genomes, environments, 3): x, y, heading at the end."""
    trace: np.ndarray | None = None
    """(genomes, environments, max_steps, len(TRACE_COLUMNS)) when asked for; rows past ``steps`` are NaN."""

    def individual_fitness(self) -> np.ndarray:
        """F of equation 4: mean over environments (genomes,)."""
        return self.fitness.mean(axis=1)


@njit_serial
def _sigmoid(x):
    return 1.0 / (1.0 + math.exp(-x))


@njit_serial
def _tile_at(x, y, centres, radius2):
    """Highest tile whose circle holds (x, y), -1 if none."""
    for t in range(centres.shape[0] - 1, -1, -1):
        dx = x - centres[t, 0]
        dy = y - centres[t, 1]
        if dx * dx + dy * dy <= radius2:
            return t
    return -1


@njit_serial
def _hidden_rates(p, hidden, f_hid):
    for j in range(N_HIDDEN):
        f_hid[j] = _sigmoid(hidden[j] + p[BIAS_HIDDEN_START + j])


@njit_serial
def _outputs(p, f_hid, f_out):
    """Output firing rates from the hidden firing rates (equation 3 and the output bias)."""
    for o in range(N_OUTPUTS):
        acc = 0.0
        for j in range(N_HIDDEN):
            acc += p[W_OUT_START + j * N_OUTPUTS + o] * f_hid[j]
        f_out[o] = _sigmoid(acc + p[BIAS_OUTPUT])


@njit_serial
def _reverses(p, f_hid):
    """Whether the reversal neuron, at the hidden firing rates ``f_hid``, reverses the sensor values."""
    acc = 0.0
    for j in range(N_HIDDEN):
        acc += p[W_REVERSAL_START + j] * f_hid[j]
    return _sigmoid(acc + p[BIAS_OUTPUT]) > REVERSAL_THRESHOLD


@njit_serial
def _to_components(raw, matrix, offset):
    """Each cell's (R, G, B) in ``raw`` (cells, 3) replaced by its colour-space components."""
    for c in range(raw.shape[0]):
        r, g, b = raw[c, 0], raw[c, 1], raw[c, 2]
        for k in range(3):
            raw[c, k] = matrix[k, 0] * r + matrix[k, 1] * g + matrix[k, 2] * b + offset[k]


@njit_serial
def run_trial(p, e, envs, trial, maps, tables, result, trace):
    """One robot in environment ``e`` of the :class:`EnvironmentTables` ``envs``, under the
    :class:`TrialScalars` ``trial``, seeing through the world maps and sensor tables.
    ``p``: decoded parameters (243,), or (249,) with the reversal neuron, in genome layout. Writes ``result`` (the ``RESULT_SLOTS``)
    and, if ``trace`` has rows, one row per step (the ``TRACE_COLUMNS``)."""
    record = trace.shape[0] > 0
    world = envs.world_of_env[e]
    x, y, heading = envs.starts[e, 0], envs.starts[e, 1], envs.starts[e, 2]
    noise_seed, noise_channel = envs.noise_seeds[e], envs.noise_channels[e]
    centres = envs.centres[envs.tile_start[e] : envs.tile_start[e + 1]]
    s_max, step_s = trial.s_max, trial.step_s
    hidden = np.zeros(N_HIDDEN)
    f_hid = np.empty(N_HIDDEN)
    f_in = np.empty(N_INPUTS)
    f_out = np.empty(N_OUTPUTS)
    raw = np.empty((N_INPUTS, 3))
    _hidden_rates(p, hidden, f_hid)  # f_hid always holds the rates of the current hidden state
    _outputs(p, f_hid, f_out)
    mix_sum = f_out[OUT_ALPHA] + f_out[OUT_BETA] + f_out[OUT_GAMMA]
    alpha, beta, gamma = f_out[OUT_ALPHA] / mix_sum, f_out[OUT_BETA] / mix_sum, f_out[OUT_GAMMA] / mix_sum
    if trial.perception == GREY:
        alpha, beta, gamma = 1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0
    reversed_ = trial.reversal and _reverses(p, f_hid)
    x0, y0 = x, y
    radius2 = trial.radius * trial.radius
    penultimate = centres.shape[0] - GOAL_TILES_FROM_END
    gain = p[GAIN]
    wheel_sum = 0.0
    steps = 0
    left_road = False
    nonfinite = False
    tile = 0
    reached = 0
    for t in range(trial.max_steps):
        sense_one(maps, tables, world, x, y, heading, raw)
        if noise_channel >= 0:
            base = np.uint64(t) * np.uint64(N_INPUTS)
            for c in range(N_INPUTS):
                raw[c, noise_channel] = noise_channel_value_jit(uniform_at(noise_seed, base + np.uint64(c)), trial.noise_amplitude)
        if trial.colour_transform:
            _to_components(raw, trial.colour_matrix, trial.colour_offset)
        for c in range(N_INPUTS):
            value = alpha * raw[c, 0] + beta * raw[c, 1] + gamma * raw[c, 2]
            if reversed_:
                value = 1.0 - value
            f_in[c] = _sigmoid(gain * value + p[BIAS_INPUT])
            if record:
                trace[t, TRACE_SENSOR + c] = value
        for k in range(N_HIDDEN):
            drive = 0.0
            for i in range(N_INPUTS):
                drive += p[W_IN_START + i * N_HIDDEN + k] * f_in[i]
            for j in range(N_HIDDEN):
                drive += p[W_HH_START + j * N_HIDDEN + k] * f_hid[j]
            hidden[k] += step_s / p[TAU_START + k] * (drive - hidden[k])
        _hidden_rates(p, hidden, f_hid)
        _outputs(p, f_hid, f_out)
        s_left = (f_out[LEFT_PLUS] - f_out[LEFT_MINUS]) * s_max
        s_right = (f_out[RIGHT_PLUS] - f_out[RIGHT_MINUS]) * s_max
        mix_sum = f_out[OUT_ALPHA] + f_out[OUT_BETA] + f_out[OUT_GAMMA]
        if not (math.isfinite(s_left) and math.isfinite(s_right) and math.isfinite(mix_sum) and mix_sum > 0.0):
            nonfinite = True
            steps = t + 1
            break
        if record:
            trace[t, TRACE_S_LEFT] = s_left
            trace[t, TRACE_S_RIGHT] = s_right
            trace[t, TRACE_ALPHA] = alpha
            trace[t, TRACE_BETA] = beta
            trace[t, TRACE_GAMMA] = gamma
            trace[t, TRACE_REVERSED] = 1.0 if reversed_ else 0.0
        if trial.perception == DYNAMIC:
            alpha, beta, gamma = f_out[OUT_ALPHA] / mix_sum, f_out[OUT_BETA] / mix_sum, f_out[OUT_GAMMA] / mix_sum
            reversed_ = trial.reversal and _reverses(p, f_hid)
        wheel_sum += wheel_term_jit(s_left, s_right, s_max)
        x, y, heading = differential_drive_jit(x, y, heading, s_left, s_right, trial.track, step_s)
        steps = t + 1
        now = _tile_at(x, y, centres, radius2)
        if record:
            trace[t, TRACE_T] = t
            trace[t, TRACE_X] = x
            trace[t, TRACE_Y] = y
            trace[t, TRACE_HEADING] = heading
            trace[t, TRACE_ON_ROAD] = 1.0 if now >= 0 else 0.0
            trace[t, TRACE_TILE] = now
        if now < 0:
            left_road = True
            break
        tile = now
        reached = max(reached, now)
        if trial.stop_at_penultimate and reached >= penultimate:
            break
    ratio = math.hypot(x - x0, y - y0) / envs.d_ref[e]
    if nonfinite:
        fitness = NONFINITE_TRIAL_FITNESS
    else:
        fitness = trial_fitness_jit(wheel_sum, ratio, tile == 0, left_road, trial.h_reward, trial.t_norm, trial.eta, trial.lam)
    result[R_FITNESS] = fitness
    result[R_STEPS] = steps
    result[R_LEFT_ROAD] = 1.0 if left_road else 0.0
    result[R_TILES_REACHED] = reached
    result[R_LAST_TILE] = tile
    result[R_DISTANCE_RATIO] = ratio
    result[R_WHEEL_SUM] = wheel_sum
    result[R_NONFINITE] = 1.0 if nonfinite else 0.0
    result[R_X] = x
    result[R_Y] = y
    result[R_HEADING] = heading


@njit_parallel
def _run_trials(params, genome_of, env_of, envs, trial, maps, tables, results, traces):
    """Trial i: genome ``genome_of[i]`` (a row of ``params``) in environment ``env_of[i]``,
    writing ``results[i]`` and, if ``traces`` has rows, ``traces[i]``."""
    record = traces.shape[0] > 0
    for i in numba.prange(genome_of.shape[0]):
        trace = traces[i] if record else traces[0:0, 0]
        run_trial(params[genome_of[i]], env_of[i], envs, trial, maps, tables, results[i], trace)


class TrialEngine:
    """Runs genomes on a fixed list of environments (their world maps are built once).

    ``map_buffer``: build the maps into this reusable storage (an evolution passes the same
    one every generation); the engine is then valid until the buffer's next use.
    """

    def __init__(self, environments: list[Environment], settings: TrialSettings = TrialSettings(), camera: Camera = Camera(),
                 map_buffer: MapBuffer | None = None):
        if not environments:
            raise ValueError("a TrialEngine needs at least one environment")
        if settings.perception not in PERCEPTION_MODES:
            raise ValueError(f"unknown perception {settings.perception!r}: expected one of {', '.join(PERCEPTION_MODES)}")
        if settings.sensor_preset not in PRESETS:
            raise ValueError(f"unknown sensor preset {settings.sensor_preset!r}: expected one of {', '.join(PRESETS)}")
        colour_space_map(settings.colour_space)  # an unknown space is refused here, before any map is built
        self.environments = list(environments)
        self.settings = settings
        # environments that share a scene and a road (e.g. several start headings) share one world map
        world_index: dict[tuple[int, int], int] = {}
        worlds = []
        for env in self.environments:
            key = (id(env.scene), id(env.road))
            if key not in world_index:
                world_index[key] = len(worlds)
                worlds.append((env.scene, env.road))
        self._world_of_env = np.array([world_index[(id(env.scene), id(env.road))] for env in self.environments], np.int64)
        maps = build_sensor_maps(worlds, camera, settings.sensor_preset, map_buffer)
        self.sensor = FastSensor(maps, [scene.sky for scene, _ in worlds], camera, settings.sensor_preset)
        roads = [env.road for env in self.environments]
        d_ref = np.array([np.hypot(*(r.centres[-1] - r.centres[0])) for r in roads])
        if np.any(d_ref <= 0):
            raise ValueError("every road's last tile must lie away from its first (D_r > 0)")
        self._tables = EnvironmentTables(
            starts=np.array([[r.centres[0, 0], r.centres[0, 1], env.start_heading] for r, env in zip(roads, self.environments)]),
            noise_seeds=np.array([env.noise_seed for env in self.environments], dtype=np.uint64),
            noise_channels=np.array([env.scene.noise_channel for env in self.environments], dtype=np.int64),
            centres=np.concatenate([r.centres for r in roads]),
            tile_start=np.concatenate([[0], np.cumsum([r.n_tiles for r in roads])]).astype(np.int64),
            d_ref=d_ref,
            world_of_env=self._world_of_env,
        )

    def _check_width(self, genomes: np.ndarray) -> None:
        n = self.settings.n_genes
        if genomes.ndim != 2 or genomes.shape[1] != n:
            with_or_without = "with" if self.settings.reversal_neuron else "without"
            raise ValueError(f"genomes must be (n, {n}) for networks {with_or_without} the reversal neuron "
                             f"(trial.reversal_neuron = {str(self.settings.reversal_neuron).lower()}), got {genomes.shape}")

    @property
    def n_environments(self) -> int:
        return len(self.environments)

    def run(self, genomes: np.ndarray, trace: bool = False, max_steps: int | None = None) -> TrialResults:
        """Every genome (n, 243), or (n, 249) with the reversal neuron, on every environment."""
        genomes = np.atleast_2d(np.asarray(genomes, dtype=np.float64))
        self._check_width(genomes)
        n_g, n_e = genomes.shape[0], self.n_environments
        genome_of = np.repeat(np.arange(n_g), n_e)
        env_of = np.tile(np.arange(n_e), n_g)
        res = self.run_pairs(genomes, genome_of, env_of, trace, max_steps)
        return TrialResults(**{k: (v.reshape((n_g, n_e) + v.shape[1:]) if v is not None else None) for k, v in res.items()})

    def run_pairs(self, genomes, genome_of, env_of, trace=False, max_steps=None) -> dict:
        """Chosen (genome, environment) pairs; flat result arrays."""
        s = self.settings
        steps = s.max_steps if max_steps is None else int(max_steps)
        self._check_width(np.atleast_2d(genomes))
        params = decode_batch(genomes, s.genes)
        n = genome_of.size
        results = np.empty((n, N_RESULTS))
        traces = np.full((n, steps, len(TRACE_COLUMNS)), np.nan) if trace else np.empty((0, 0, len(TRACE_COLUMNS)))
        with numba.parallel_chunksize(1):  # trials end at different times: hand them out one by one
            _run_trials(params, np.ascontiguousarray(genome_of, np.int64), np.ascontiguousarray(env_of, np.int64), self._tables,
                        trial_scalars(s, steps), self.sensor.maps, self.sensor.tables, results, traces)
        return dict(
            fitness=results[:, R_FITNESS], steps=results[:, R_STEPS].astype(np.int64), left_road=results[:, R_LEFT_ROAD] > 0,
            tiles_reached=results[:, R_TILES_REACHED].astype(np.int64), last_tile=results[:, R_LAST_TILE].astype(np.int64),
            distance_ratio=results[:, R_DISTANCE_RATIO], wheel_sum=results[:, R_WHEEL_SUM], nonfinite=results[:, R_NONFINITE] > 0,
            final_pose=results[:, R_X : R_HEADING + 1], trace=traces if trace else None,
        )
