"""An evolutionary run: the generation loop and its records.

Every random draw of generation g comes from a generator seeded by
(seed, stream, g) through ``SeedSequence``: the optimiser's start, the
environments of each generation, its ``tell`` (the GA's breeding) and its ``ask``.
A run's state is therefore just (next generation, the population it evaluates, the
optimiser's state arrays, records), and resuming from a checkpoint continues exactly
where an uninterrupted run would have been, whichever optimiser (:mod:`roadevo.optim`).
The files of a run directory and its atomic checkpoints are :mod:`roadevo.evolution.rundir`.
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path
from typing import Callable, Sequence

import numba
import numpy as np

from roadevo.config import ExperimentConfig, config_to_toml, load_config
from roadevo.errors import RunDirError
from roadevo.evolution.rundir import (BEST_GENOMES_FILE, CHECKPOINT_FILE, CONFIG_FILE, GENERATIONS_FILE, RunState,
                                      archived_state, atomic_write_bytes, has_checkpoint, load_checkpoint, read_generations, record_session,
                                      run_lock, save_checkpoint)
from roadevo.optim import Optimizer, get_optimizer
from roadevo.optim.ga_operators import rank
from roadevo.optim.restarts import restart_due
from roadevo.scene.road import random_road
from roadevo.scene.scenes import colour_scene
from roadevo.scene.world_map import MapBuffer
from roadevo.trial.engine import Environment, TrialEngine, TrialSettings
from roadevo.trial.fitness import genome_fitness, worst_scene_weight_at

STREAM_INITIAL, STREAM_ENVIRONMENTS, STREAM_BREEDING, STREAM_ASK, STREAM_RESTART = 0, 1, 2, 3, 4
"""Generator streams: the optimiser's ``init``, the environments, its ``tell``, its ``ask``, and
its ``init`` again when it restarts (:mod:`roadevo.optim.restarts`)."""


def rng_for(cfg: ExperimentConfig, stream: int, generation: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([cfg.seed, stream, generation]))


def trial_settings(cfg: ExperimentConfig) -> TrialSettings:
    return TrialSettings(
        max_steps=cfg.trial.max_steps, robot=cfg.robot, fitness=cfg.fitness, genes=cfg.genes,
        on_road_radius_m=cfg.trial.on_road_radius_m, sensor_preset=cfg.trial.sensor_preset,
        perception=cfg.trial.perception, noise_amplitude=cfg.trial.noise_amplitude,
        colour_space=cfg.trial.colour_space, reversal_neuron=cfg.trial.reversal_neuron,
    )


def draw_environments(cfg: ExperimentConfig, generation: int) -> list[Environment]:
    """The environments every individual of ``generation`` faces: each new road (left-first,
    right-first, alternating) in each colour scene, with its own start heading and noise seed."""
    rng = rng_for(cfg, STREAM_ENVIRONMENTS, generation)
    env_cfg = cfg.environments
    envs = []
    for r in range(env_cfg.roads_per_generation):
        road = random_road(rng, env_cfg.tiles, env_cfg.bound_deg, "left" if r % 2 == 0 else "right",
                           tile_angles=env_cfg.tile_angles)
        for scene in env_cfg.scenes:
            heading = road.headings[0] + math.radians(rng.uniform(-env_cfg.start_heading_deg, env_cfg.start_heading_deg))
            seed = int(rng.integers(0, 2**63 - 1))
            envs.append(Environment(colour_scene(scene, env_cfg.texture_seed, env_cfg.scene_contrast), road, heading, seed))
    return envs


def initial_state(cfg: ExperimentConfig) -> RunState:
    """Generation 0 of a run: the optimiser started and asked for its first population."""
    opt = get_optimizer(cfg.optimizer.name)
    population, state = _start(opt, opt.params_of(cfg), cfg, STREAM_INITIAL, 0)
    return RunState(0, population, optimizer_state=state)


def _start(opt: Optimizer, params, cfg: ExperimentConfig, init_stream: int, generation: int):
    """The optimiser started on ``init_stream`` and asked for ``generation``'s genomes: the run's
    first start (STREAM_INITIAL, generation 0) or a restart (STREAM_RESTART)."""
    started = opt.init(rng=rng_for(cfg, init_stream, generation), params=params, n_genes=cfg.n_genes)
    return opt.ask(rng=rng_for(cfg, STREAM_ASK, generation), state=started, params=params)


def run_generation(cfg: ExperimentConfig, generation: int, population: np.ndarray, map_buffer: MapBuffer | None = None,
                   best_fitness: Sequence[float] = ()):
    """Evaluate ``population`` on the generation's environments: (individual fitness, results, environments).
    ``map_buffer``: reusable storage for the generation's world maps (see :class:`MapBuffer`);
    ``best_fitness``: the recorded best fitness of the generations before, which a blend started
    by the run's escape needs (``fitness.worst_scene_after_escape``)."""
    envs = draw_environments(cfg, generation)
    engine = TrialEngine(envs, trial_settings(cfg), cfg.camera, map_buffer)
    results = engine.run(population)
    fitness = genome_fitness(results.fitness, [env.scene.name for env in envs], worst_scene_weight_at(cfg.fitness, generation, best_fitness))
    return fitness, results, envs


def _generations_done(out: Path) -> int:
    return len(read_generations(out)) if (out / GENERATIONS_FILE).exists() else 0


@dataclasses.dataclass(frozen=True)
class Recorded:
    """An archived run's records, which its re-evolution must reproduce before it goes on."""

    records: list[dict]
    best_genomes: np.ndarray


def prepare_run_dir(out: Path, cfg: ExperimentConfig | None, resume: bool,
                    generations: int | None = None) -> tuple[ExperimentConfig, RunState, Recorded | None]:
    """Create a run directory for ``cfg``, or with ``resume`` reopen one (its saved config rules;
    ``generations`` may extend it). Returns the config to use, the state to continue from and,
    for an archived run being extended, the records its re-evolution must match (else None).

    Resuming without any checkpoint starts from generation 0 only when nothing was recorded
    (a run killed before its first save); otherwise generations.csv holds work the directory
    can no longer continue exactly, and the run is refused rather than silently restarted.
    The one exception is an archived run (finished, checkpoints deleted) that is extended: it
    is evolved again from generation 0, and each re-evolved generation must equal its record
    (a run is a pure function of its config) before the new generations are added."""
    cfg_path = out / CONFIG_FILE
    if resume:  # a run directory: evolve's run_lock has checked
        saved = load_config(cfg_path)
        if cfg is not None and dataclasses.replace(cfg, generations=saved.generations) != saved:
            raise RunDirError(f"{out}: the run was started with another config; resume it without --config/--seed")
        if generations is not None and generations != saved.generations:
            done = _generations_done(out)
            if generations < done:
                raise RunDirError(f"{out}: cannot shorten the run to {generations} generations: {done} are done")
            recorded = None
            if done and not has_checkpoint(out):
                archived = archived_state(out, saved)
                if archived is None:
                    raise RunDirError(f"{out / CHECKPOINT_FILE}: missing, but {GENERATIONS_FILE} records {done} generations "
                                      f"of {saved.generations}: the run cannot be extended to {generations} generations "
                                      f"(it is neither resumable nor a finished, archived run)")
                recorded = Recorded(archived.records, np.array(archived.best_genomes))
            saved = dataclasses.replace(saved, generations=generations)
            if recorded is not None:  # config.toml changes once the records are reproduced
                return saved, initial_state(saved), recorded
            atomic_write_bytes(cfg_path, config_to_toml(saved).encode())
        if not has_checkpoint(out):
            archived = archived_state(out, saved)
            if archived is not None:
                return saved, archived, None
            done = _generations_done(out)
            if done:
                raise RunDirError(f"{out / CHECKPOINT_FILE}: missing, but {GENERATIONS_FILE} records {done} generations: "
                                  f"the run cannot be resumed exactly (move {out} away to start it again)")
            return saved, initial_state(saved), None
        return saved, load_checkpoint(out, saved), None
    if generations is not None:  # a new run: evolve has checked that it has a config
        cfg = dataclasses.replace(cfg, generations=generations)
    if has_checkpoint(out):
        raise RunDirError(f"{out}: already holds a run; use --resume to continue it or choose another --out")
    atomic_write_bytes(cfg_path, config_to_toml(cfg).encode())
    return cfg, initial_state(cfg), None


def evolve(cfg: ExperimentConfig | None, out: str | Path, resume: bool = False, generations: int | None = None,
           on_generation: Callable[[dict, int], None] | None = None,
           on_re_evolve: Callable[[int], None] | None = None) -> RunState:
    """Run the evolution of ``cfg`` in directory ``out``, or continue the one there (``resume``;
    ``cfg`` may then be None). ``on_generation(record, total)`` is called after each generation;
    ``on_re_evolve(recorded)``, before an archived run is evolved again to be extended, with the
    number of its recorded generations. The optimiser is ``cfg.optimizer.name`` (:mod:`roadevo.optim`).
    The run directory is locked while it is evolved (:func:`roadevo.evolution.rundir.run_lock`):
    a second process on the same run is refused before it changes anything."""
    out = Path(out)
    if cfg is not None:
        get_optimizer(cfg.optimizer.name)  # a missing optional library fails before the run directory exists
    if not resume and cfg is None:
        raise ValueError("a new run needs a config")
    with run_lock(out, create=not resume):
        return _evolve_locked(cfg, out, resume, generations, on_generation, on_re_evolve)


def _evolve_locked(cfg: ExperimentConfig | None, out: Path, resume: bool, generations: int | None,
                   on_generation: Callable[[dict, int], None] | None,
                   on_re_evolve: Callable[[int], None] | None) -> RunState:
    """:func:`evolve` once it holds the run directory's lock."""
    cfg, state, recorded = prepare_run_dir(out, cfg, resume, generations)
    replayed = len(recorded.records) if recorded else 0
    if replayed and on_re_evolve:
        on_re_evolve(replayed)
    opt = get_optimizer(cfg.optimizer.name)
    params = opt.params_of(cfg)
    if cfg.run.threads:
        numba.set_num_threads(min(cfg.run.threads, numba.config.NUMBA_NUM_THREADS))
    last_save = time.monotonic()
    scene_ids = list(cfg.environments.scenes)
    map_buffer = MapBuffer()  # one generation's maps at a time: each build reuses the last one's memory
    first_new = max(state.next_generation, replayed)  # this session's first generation beyond the records
    session_recorded = False
    while state.next_generation < cfg.generations:
        g = state.next_generation
        t0 = time.perf_counter()
        fitness, results, envs = run_generation(cfg, g, state.population, map_buffer, [r["best_fitness"] for r in state.records])
        order = rank(fitness)
        best = int(order[0])
        finite = fitness[np.isfinite(fitness)]
        per_env = results.fitness[best]
        rec = {
            "generation": g,
            "best_fitness": float(fitness[best]),
            "mean_fitness": float(finite.mean()) if finite.size else math.nan,
            "std_fitness": float(finite.std()) if finite.size else math.nan,
            "median_fitness": float(np.median(finite)) if finite.size else math.nan,
            "worst_fitness": float(fitness[order[-1]]),
            "best_index": best,
        }
        for s in scene_ids:
            rec[f"best_scene{s}_fitness"] = float(np.mean([f for f, env in zip(per_env, envs) if env.scene.name == f"scene{s}"]))
        rec["nonfinite_trials"] = int(results.nonfinite.sum())
        if g < replayed:
            check_reproduced(out, g, rec, state.population[best], recorded)
        state.best_genomes.append(state.population[best].copy())
        restarts = cfg.optimizer.restart
        if restarts.after_flat_generations and restart_due([r["std_fitness"] for r in state.records] + [rec["std_fitness"]], restarts):
            # the population went flat: start afresh; generation g's fitness is not told
            state.population, state.optimizer_state = _start(opt, params, cfg, STREAM_RESTART, g + 1)
        else:
            state.population, state.optimizer_state = _tell_ask(opt, params, cfg, g, state, fitness)
        state.next_generation = g + 1
        # a re-evolved generation keeps its record's seconds: the file then keeps the original run's times
        rec["seconds"] = recorded.records[g]["seconds"] if g < replayed else time.perf_counter() - t0
        state.records.append(rec)
        done = state.next_generation >= cfg.generations
        if state.next_generation < replayed:
            pass  # nothing to save while the records are being reproduced: the directory stays as it was
        elif done or state.next_generation == replayed or time.monotonic() - last_save >= cfg.run.checkpoint_seconds:
            if state.next_generation == replayed:
                atomic_write_bytes(out / CONFIG_FILE, config_to_toml(cfg).encode())
            if not session_recorded:  # with this session's first save: the directory now holds its work
                record_session(out, first_new)
                session_recorded = True
            save_checkpoint(out, cfg, state)
            last_save = time.monotonic()
        if on_generation:
            on_generation(rec, cfg.generations)
    return state


def check_reproduced(out: Path, generation: int, record: dict, best_genome: np.ndarray, recorded: Recorded) -> None:
    """Raise RunDirError unless re-evolved ``generation`` equals the archived record, bit for bit
    (``record`` has every column but the wall-clock seconds, which are never reproduced)."""
    expected = recorded.records[generation]
    for column, value in record.items():
        if not (value == expected[column] or (value != value and expected[column] != expected[column])):
            raise RunDirError(f"{out / GENERATIONS_FILE}: re-evolving the archived run to extend it, generation {generation} "
                              f"gave {column} = {value!r}, but the record says {expected[column]!r}: this code does not "
                              f"reproduce the run (restore its checkpoint to extend it); the run directory is unchanged")
    kept = recorded.best_genomes[generation]
    if not np.isnan(kept).all() and not np.array_equal(best_genome, kept):  # NaN: a generation not kept
        raise RunDirError(f"{out / BEST_GENOMES_FILE}: re-evolving the archived run to extend it, generation {generation}'s "
                          f"best genome differs from the recorded one: this code does not reproduce the run")


def _tell_ask(opt: Optimizer, params, cfg: ExperimentConfig, g: int, state: RunState, fitness: np.ndarray):
    """Tell the optimiser generation ``g``'s fitness, ask it for generation g + 1's genomes."""
    told = opt.tell(rng=rng_for(cfg, STREAM_BREEDING, g), state=state.optimizer_state, population=state.population,
                    fitness=fitness, params=params)
    return opt.ask(rng=rng_for(cfg, STREAM_ASK, g + 1), state=told, params=params)
