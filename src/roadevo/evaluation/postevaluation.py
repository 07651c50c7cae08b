"""The paper's post-evaluation: Test I (unseen road shapes and start headings) and Test II
(texture pairs), the agents they evaluate, and the rows of their results (the files are
written by :mod:`roadevo.analysis.postevaluation_files`).

Both suites are pure functions of a seed: every agent of every run faces exactly the same
trials. Their draws come from ``SeedSequence(seed, spawn_key=(tag, stream))``, which hashes
at least six 32-bit words ending in a non-zero one; evolution's ``SeedSequence([seed,
stream, generation])`` hashes at most four (zero-padded), so no evolution stream can use the
same entropy as a suite's, whatever the seeds.

A trial succeeds when the robot reaches the penultimate tile (the trial then stops, as the
road's end in the field of view makes the last tile meaningless); every trial records the
percentage of the way from the first to the penultimate tile it got, which is 100 exactly
when it succeeded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from dataclasses import replace as dc_replace
from itertools import permutations
from pathlib import Path

import numpy as np
from tqdm import tqdm

from roadevo.camera.camera import Camera
from roadevo.config import ExperimentConfig, load_config
from roadevo.errors import RunDirError, UsageError
from roadevo.evaluation.agents import Agent, load_agent, run_config, run_label, validate_genome
from roadevo.evolution.run import trial_settings
from roadevo.evolution.rundir import (BEST_GENOMES_FILE, CONFIG_FILE, best_genome_of, load_best_genomes, read_generations,
                                      require_run_dir)
from roadevo.robot.kinematics import RobotParams
from roadevo.scene.road import DEFAULT_TILE_ANGLES, Road, bend_road, random_road, straight_road
from roadevo.scene.scenes import colour_scene, texture_scene
from roadevo.scene.texture import DEFAULT_SCENE_CONTRAST, TEXTURE_NAMES
from roadevo.scene.world_map import MapBuffer
from roadevo.trial.engine import Environment, TrialEngine, TrialSettings
from roadevo.trial.fitness import final_ranking_from

DEFAULT_SUITE_SEED = 2013
"""Seed of both suites' roads and noise (any value gives suites disjoint from evolution's)."""
_SUITE_TAG = 0x7E57
"""First word of the suites' spawn keys (see above)."""

POSTEVAL_SECONDS = 200.0
"""Length of a post-evaluation trial: enough to drive the 28 m road at 47 % of S_max (the
paper does not give the length; evolution's 36 s would end before the road does)."""


def postevaluation_steps(step_s: float) -> int:
    """Control steps of ``step_s`` seconds in a post-evaluation trial of :data:`POSTEVAL_SECONDS`."""
    return int(round(POSTEVAL_SECONDS / step_s))


POSTEVAL_MAX_STEPS = postevaluation_steps(RobotParams().step_s)
"""Steps per post-evaluation trial at the paper's ΔT = 0.2 s (1000); a run with another control
step gets its own count, the same 200 s (:func:`postevaluation_settings`)."""

TEST1_TILES = 28
"""Tiles of a Test I road: 27 spacings of 1.05 m = 28.35 m, the paper's "28 m"."""
TEST1_RANDOM_BOUNDS = (20.0, 30.0, 40.0, 50.0)
"""±bounds of the per-tile heading change of the random roads (two roads each)."""
TEST1_BEND_ANGLES = (20.0, 30.0, 40.0)
"""Constant per-tile turns of the bend roads (one starting left, one right, each)."""
TEST1_SCENES = (1, 2, 3)
TEST1_HEADINGS = (-45.0, -22.5, 0.0, 22.5, 45.0)
"""Start headings in degrees, relative to the first tile."""

TEST2_TILES = 20
TEST2_BOUND = 20.0
TEST2_ROADS = 75
"""Evolution-style roads of Test II: 20 tiles, ±20°, first bend alternating left and right."""

ENV_CHUNK = 20
"""Environments per trial engine. Each builds its own world colour map (measured: 8 to 20 MB
for the Test I roads, 7 to 16 MB for Test II's), so a chunk's maps stay under 0.5 GB."""

SIDES = ("left", "right")


@dataclass(frozen=True, eq=False)
class Test1Trial:
    """One Test I trial: a road shape in a colour scene from a start heading."""

    index: int
    road_kind: str
    """'random', 'bend' or 'straight'."""
    bound_or_angle: float
    """±bound (random), per-tile turn (bend) in degrees; 0 for the straight road."""
    first: str
    """Direction of the first bend ('left' or 'right'); '' for the straight road."""
    scene: int
    heading_deg: float
    noise_seed: int
    road: Road

    def environment(self, texture_seed: int, scene_contrast: float = DEFAULT_SCENE_CONTRAST) -> Environment:
        return Environment(colour_scene(self.scene, texture_seed, scene_contrast), self.road,
                           float(self.road.headings[0] + math.radians(self.heading_deg)), self.noise_seed)

    def columns(self) -> dict:
        return {"trial": self.index, "scene": self.scene, "road_kind": self.road_kind,
                "bound_or_angle": self.bound_or_angle, "first": self.first, "heading": self.heading_deg}


@dataclass(frozen=True, eq=False)
class Test2Trial:
    """One Test II trial: an evolution-style road with one texture on another, heading 0."""

    index: int
    road_texture: str
    ground_texture: str
    road_index: int
    first: str
    noise_seed: int
    road: Road

    def environment(self, texture_seed: int, scene_contrast: float = DEFAULT_SCENE_CONTRAST) -> Environment:
        # texture scenes carry no noise channel: the seed is kept so the environment is complete;
        # their textures are named images, which the colour scenes' contrast does not touch
        return Environment(texture_scene(self.road_texture, self.ground_texture, texture_seed), self.road,
                           float(self.road.headings[0]), self.noise_seed)

    def columns(self) -> dict:
        return {"trial": self.index, "road_texture": self.road_texture, "ground_texture": self.ground_texture,
                "road_index": self.road_index, "first": self.first}


TEST1_COLUMNS = ("agent", "run", "generation", "trial", "scene", "road_kind", "bound_or_angle", "first", "heading",
                 "success", "tiles_reached", "tiles_traversed_pct", "steps")
TEST2_COLUMNS = ("agent", "run", "generation", "trial", "road_texture", "ground_texture", "road_index", "first",
                 "success", "tiles_reached", "tiles_traversed_pct", "steps")


def check_suite_seed(seed: int) -> int:
    """``seed`` when it can seed a suite (an integer >= 0); otherwise UsageError saying so."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise UsageError(f"suite seed: expected an integer >= 0 (default {DEFAULT_SUITE_SEED}), got {seed!r}")
    return int(seed)


def _suite_rng(seed: int, test: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(_SUITE_TAG, test)))


def test1_roads(seed: int = DEFAULT_SUITE_SEED, *, tile_angles: str = DEFAULT_TILE_ANGLES) -> list[tuple[str, float, str, Road]]:
    """The 15 road shapes of Test I as (kind, bound or angle, first bend, road). ``tile_angles``:
    how the random roads read their angles, as the evaluated runs' evolution did
    (``environments.tile_angles``); the bends turn by a constant angle per tile in either reading."""
    rng = _suite_rng(seed, 1)
    roads = []
    for bound in TEST1_RANDOM_BOUNDS:
        for side in SIDES:  # the two roads of a bound: one starting left, one right, as in evolution
            roads.append(("random", bound, side, random_road(rng, TEST1_TILES, bound, side, tile_angles=tile_angles)))
    for angle in TEST1_BEND_ANGLES:
        for side in SIDES:
            roads.append(("bend", angle, side, bend_road(angle, TEST1_TILES, side)))
    roads.append(("straight", 0.0, "", straight_road(TEST1_TILES)))
    return roads


def test1_suite(seed: int = DEFAULT_SUITE_SEED, *, tile_angles: str = DEFAULT_TILE_ANGLES) -> list[Test1Trial]:
    """The 225 trials of Test I: 15 road shapes × 3 colour scenes × 5 start headings,
    each with its own fixed noise seed (``tile_angles``: see :func:`test1_roads`)."""
    roads = test1_roads(seed, tile_angles=tile_angles)
    noise = _suite_rng(seed, 3)
    trials = []
    for kind, value, first, road in roads:
        for scene in TEST1_SCENES:
            for heading in TEST1_HEADINGS:
                trials.append(Test1Trial(len(trials), kind, value, first, scene, heading, int(noise.integers(0, 2**63 - 1)), road))
    return trials


def test2_suite(n_roads: int = TEST2_ROADS, seed: int = DEFAULT_SUITE_SEED, *, tile_angles: str = DEFAULT_TILE_ANGLES) -> list[Test2Trial]:
    """The trials of Test II: all 30 ordered (road, ground) pairs of the six textures ×
    ``n_roads`` evolution-style roads (paper: 75, so 2250 trials), heading 0; ``tile_angles``:
    the evaluated runs' reading of a road's angles."""
    if n_roads < 1:
        raise UsageError(f"Test II needs at least one road, got {n_roads}")
    rng = _suite_rng(seed, 2)
    roads = [random_road(rng, TEST2_TILES, TEST2_BOUND, SIDES[k % 2], tile_angles=tile_angles) for k in range(n_roads)]
    noise = _suite_rng(seed, 4)
    trials = []
    for road_tex, ground_tex in permutations(TEXTURE_NAMES, 2):
        for k, road in enumerate(roads):
            trials.append(Test2Trial(len(trials), road_tex, ground_tex, k, SIDES[k % 2], int(noise.integers(0, 2**63 - 1)), road))
    return trials


def run_configs(agents: list[Agent]) -> dict[Path | None, ExperimentConfig]:
    """The config of each agent's run, read once per run directory."""
    configs: dict[Path | None, ExperimentConfig] = {}
    for agent in agents:
        if agent.run_dir not in configs:
            configs[agent.run_dir] = run_config(agent)
    return configs


def suite_tile_angles(agents: list[Agent]) -> str:
    """The reading of a road's tile angles (``environments.tile_angles``) that the agents' runs
    share, by which a test draws its random roads: every agent of one test faces the same trials."""
    seen: dict[str, Agent] = {}
    configs = run_configs(agents)
    for agent in agents:
        seen.setdefault(configs[agent.run_dir].environments.tile_angles, agent)
    if len(seen) > 1:
        (r1, a1), (r2, a2) = list(seen.items())[:2]
        raise UsageError(f"the agents' runs read road tile angles differently ({a1.label}: environments.tile_angles = "
                         f"{r1!r}; {a2.label}: {r2!r}), so no one suite serves them all: test them separately, or on one reading's suite "
                         "(roadevo test1 --tile-angles)")
    return next(iter(seen), DEFAULT_TILE_ANGLES)


# --- running agents on a suite -------------------------------------------------------------


@dataclass(frozen=True)
class Outcomes:
    """Results of agents × trials, arrays of shape (agents, trials)."""

    success: np.ndarray
    tiles_reached: np.ndarray
    traversed_pct: np.ndarray
    """100 · tiles reached / penultimate tile index, capped at 100."""
    steps: np.ndarray


TEST2_SENSOR_PRESET = "precise"
"""Test II's default fast-sensor preset: the one that meets the fidelity contract with the six
Test II textures (evolution's 'standard' preset is made for the colour scenes; see
docs/performance.md). Test I keeps each run's own preset: its scenes are the colour scenes."""


def postevaluation_settings(cfg: ExperimentConfig, sensor_preset: str | None = None) -> TrialSettings:
    """The run's trial settings (perception, robot, genes, sensor) made into post-evaluation
    trials: longer, and ending at the penultimate tile."""
    s = dc_replace(trial_settings(cfg), max_steps=postevaluation_steps(cfg.robot.step_s), stop_at_penultimate=True)
    return s if sensor_preset is None else dc_replace(s, sensor_preset=sensor_preset)


def evaluate_genomes(genomes: np.ndarray, trials: list, settings: TrialSettings, camera: Camera = Camera(),
                     texture_seed: int = 0, chunk: int = ENV_CHUNK, on_chunk=None, *,
                     scene_contrast: float = DEFAULT_SCENE_CONTRAST) -> Outcomes:
    """Every genome (n, 243) on every trial, ``chunk`` environments per trial engine.
    ``on_chunk(k)`` is called after each engine with the number of trials it ran;
    ``scene_contrast``: H − L of the colour scenes (``environments.scene_contrast``)."""
    genomes = np.atleast_2d(genomes)
    shape = (genomes.shape[0], len(trials))
    reached = np.empty(shape, np.int64)
    steps = np.empty(shape, np.int64)
    map_buffer = MapBuffer()  # chunks run one after another: each reuses the last one's map memory
    for start in range(0, len(trials), chunk):
        part = trials[start : start + chunk]
        engine = TrialEngine([t.environment(texture_seed, scene_contrast) for t in part], settings, camera, map_buffer)
        res = engine.run(genomes)
        reached[:, start : start + len(part)] = res.tiles_reached
        steps[:, start : start + len(part)] = res.steps
        del engine, res  # free this chunk's maps before the next chunk builds its own
        if on_chunk:
            on_chunk(len(part))
    penultimate = penultimate_tiles(trials)
    return Outcomes(reached >= penultimate, reached, 100.0 * np.minimum(reached, penultimate) / penultimate, steps)


def penultimate_tiles(trials: list) -> np.ndarray:
    """Each trial's penultimate tile index: reaching it is success (and stops the trial)."""
    return np.array([t.road.penultimate_tile for t in trials])


def traced_trials(genome: np.ndarray, trials: list, settings: TrialSettings, camera: Camera = Camera(),
                  texture_seed: int = 0, columns: list[int] | None = None, chunk: int = ENV_CHUNK, *,
                  scene_contrast: float = DEFAULT_SCENE_CONTRAST) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One genome on every trial with traces, ``chunk`` environments per trial engine: (traces
    (trials, steps, len(columns)) of the trace ``columns`` (indices into
    ``roadevo.trial.engine.TRACE_COLUMNS``; all when None), NaN past a trial's end; steps
    (trials,); success (trials,), as :func:`evaluate_genomes` judges it). Only the columns asked
    for are kept, so that a long suite's traces fit in memory."""
    parts, steps, success = [], [], []
    map_buffer = MapBuffer()
    for start in range(0, len(trials), chunk):
        part = trials[start : start + chunk]
        engine = TrialEngine([t.environment(texture_seed, scene_contrast) for t in part], settings, camera, map_buffer)
        res = engine.run(np.asarray(genome)[None], trace=True)
        parts.append(res.trace[0] if columns is None else res.trace[0][:, :, columns])
        steps.append(res.steps[0])
        success.append(res.tiles_reached[0] >= penultimate_tiles(part))
        del engine, res
    return np.concatenate(parts), np.concatenate(steps), np.concatenate(success)


def evaluate_agents(agents: list[Agent], trials: list, sensor_preset: str | None = None,
                    progress: str | None = None, *, scene_contrast: float | None = None) -> Outcomes:
    """Each agent on every trial, with its own run's settings (perception, camera, textures,
    the colour scenes' contrast: ``scene_contrast``, when given, instead of the runs').

    Agents whose runs share settings are run together, so each chunk's world maps are built
    once for all of them (building maps costs more than running one agent). ``progress``:
    the description of a progress bar over agents, or None for no bar.
    """
    configs = run_configs(agents)
    groups: dict[tuple, list[int]] = {}
    for i, agent in enumerate(agents):
        cfg = configs[agent.run_dir]
        contrast = cfg.environments.scene_contrast if scene_contrast is None else scene_contrast
        key = (postevaluation_settings(cfg, sensor_preset), cfg.camera, cfg.environments.texture_seed, contrast)
        groups.setdefault(key, []).append(i)
    shape = (len(agents), len(trials))
    out = Outcomes(np.zeros(shape, bool), np.zeros(shape, np.int64), np.zeros(shape), np.zeros(shape, np.int64))
    bar = None
    if progress is not None:
        # a group advances all its agents at once: the bar counts fractions of agents
        bar = tqdm(total=len(agents), desc=progress, dynamic_ncols=True,
                   bar_format="{l_bar}{bar}| {n:.1f}/{total_fmt} agents [{elapsed}<{remaining}]")
    agent_trials_done = 0

    def advance(k: int, m: int) -> None:
        # counted in whole agent-trials, so the bar ends exactly on its total: summing the
        # fractions m * k / len(trials) overshoots it by rounding, and tqdm warns
        nonlocal agent_trials_done
        agent_trials_done += m * k
        bar.n = agent_trials_done / len(trials)
        bar.refresh()

    for (settings, camera, texture_seed, scene_contrast), members in groups.items():
        genomes = np.stack([agents[i].genome for i in members])
        step = (lambda k, m=len(members): advance(k, m)) if bar else None
        part = evaluate_genomes(genomes, trials, settings, camera, texture_seed, on_chunk=step, scene_contrast=scene_contrast)
        for name in ("success", "tiles_reached", "traversed_pct", "steps"):
            getattr(out, name)[members] = getattr(part, name)
    if bar:
        bar.close()
    return out


# --- choosing agents ------------------------------------------------------------------------


def select_test1_agents(run_dir: str | Path, top: int = 100) -> list[Agent]:
    """The fittest individual of each of the ``top`` generations with the highest best fitness
    (fittest first; ties by earlier generation). Generations whose best fitness is NaN are skipped."""
    if top < 1:
        raise UsageError(f"--top must be >= 1, got {top}")
    run_dir = Path(run_dir)
    rows = read_generations(run_dir)
    genomes = load_best_genomes(run_dir)
    if len(rows) != genomes.shape[0]:
        raise RunDirError(f"{run_dir}: generations.csv has {len(rows)} rows but {BEST_GENOMES_FILE} holds "
                          f"{genomes.shape[0]} genomes (files from different runs?)")
    chosen = test1_generations(run_dir, top, rows)
    if not chosen:
        raise RunDirError(f"{run_dir}/generations.csv: no generation with a finite best_fitness")
    label = run_label(run_dir)
    return [Agent(validate_genome(best_genome_of(genomes, g, run_dir), f"{run_dir}/{BEST_GENOMES_FILE}[{g}]"),
                  f"{label}-{g}", run_dir, g) for g in chosen]


def test1_generations(run_dir: str | Path, top: int = 100, rows: list[dict] | None = None) -> list[int]:
    """The generations Test I takes from run ``run_dir`` (:func:`generations_for_test1`), from
    the first generation its config ranks as its last one (the blend's start, which may depend
    on the run's records: :func:`roadevo.trial.fitness.final_ranking_from`). ``rows``: its
    generations.csv rows, when already read."""
    run_dir = Path(run_dir)
    rows = read_generations(run_dir) if rows is None else rows
    fitness = load_config(require_run_dir(run_dir, CONFIG_FILE) / CONFIG_FILE).fitness
    return generations_for_test1(rows, top, final_ranking_from(fitness, [r["best_fitness"] for r in rows]))


def generations_for_test1(rows: list[dict], top: int = 100, ranked_from: int = 0) -> list[int]:
    """The generations Test I takes from a run's generations.csv rows: the ``top`` with the highest
    best fitness, fittest first, ties by earlier generation, NaN skipped; only generations from
    ``ranked_from`` on (:func:`roadevo.trial.fitness.final_ranking_from`) when the run has any."""
    eligible = [r for r in rows if r["generation"] >= ranked_from] or rows
    ranked = sorted((r for r in eligible if math.isfinite(r["best_fitness"])), key=lambda r: (-r["best_fitness"], r["generation"]))
    return [r["generation"] for r in ranked[:top]]


def parse_agent_spec(spec: str) -> Agent:
    """An agent from ``RUN_DIR`` (its fittest generation), ``RUN_DIR:GEN`` or a genome file."""
    if Path(spec).exists():
        return load_agent(spec)
    head, sep, tail = spec.rpartition(":")
    if sep and Path(head).is_dir():
        if not tail.isdigit():
            raise UsageError(f"{spec}: the generation after ':' must be a non-negative integer, got {tail!r}")
        return load_agent(head, int(tail))
    raise UsageError(f"{spec}: no such run directory or genome file (expected RUN_DIR, RUN_DIR:GEN or a .npy/.json genome)")


def check_unique_labels(agents: list[Agent]) -> None:
    """Tables name agents by label: two agents with one label would merge."""
    seen: dict[str, Agent] = {}
    for a in agents:
        if a.label in seen:
            other = seen[a.label]
            raise UsageError(f"two agents are both labelled {a.label!r} ({other.run_dir or 'genome file'} and "
                             f"{a.run_dir or 'genome file'}): give the run directories or genome files distinct names")
        seen[a.label] = a


# --- rows of the results tables --------------------------------------------------------------


def trial_rows(agents: list[Agent], trials: list, outcomes: Outcomes) -> list[dict]:
    """One dict per (agent, trial) with the columns of test1.csv / test2.csv, typed."""
    rows = []
    for i, agent in enumerate(agents):
        run = run_label(agent.run_dir) if agent.run_dir is not None else ""
        for j, trial in enumerate(trials):
            rows.append({"agent": agent.label, "run": run, "generation": agent.generation, **trial.columns(),
                         "success": int(outcomes.success[i, j]), "tiles_reached": int(outcomes.tiles_reached[i, j]),
                         "tiles_traversed_pct": float(outcomes.traversed_pct[i, j]), "steps": int(outcomes.steps[i, j])})
    return rows
