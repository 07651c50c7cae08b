"""An evolutionary run: the generation loop, its records, and atomic checkpoints.

Every random draw of generation g comes from a generator seeded by
(seed, stream, g) through ``SeedSequence``: the initial population, the
environments of each generation and the breeding step. A run's state is therefore
just (next generation, population, records), and resuming from a checkpoint
continues exactly where an uninterrupted run would have been.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numba
import numpy as np

from roadevo.config import ExperimentConfig, config_to_toml, load_config
from roadevo.controller.ctrnn import N_GENES
from roadevo.errors import RunDirError
from roadevo.evolution.engine import Environment, TrialEngine, TrialSettings
from roadevo.evolution.ga import initial_population, next_generation, rank
from roadevo.scene.road import random_road
from roadevo.scene.scenes import colour_scene
from roadevo.scene.world_map import MapBuffer

STREAM_INITIAL, STREAM_ENVIRONMENTS, STREAM_BREEDING = 0, 1, 2

CONFIG_FILE = "config.toml"
GENERATIONS_FILE = "generations.csv"
BEST_GENOMES_FILE = "best_genomes.npy"
CHECKPOINT_FILE = "checkpoint.npz"


def rng_for(cfg: ExperimentConfig, stream: int, generation: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([cfg.seed, stream, generation]))


def trial_settings(cfg: ExperimentConfig) -> TrialSettings:
    return TrialSettings(
        max_steps=cfg.trial.max_steps, robot=cfg.robot, fitness=cfg.fitness, genes=cfg.genes,
        on_road_radius_m=cfg.trial.on_road_radius_m, sensor_preset=cfg.trial.sensor_preset,
        perception=cfg.trial.perception, noise_amplitude=cfg.trial.noise_amplitude,
    )


def draw_environments(cfg: ExperimentConfig, generation: int) -> list[Environment]:
    """The environments every individual of ``generation`` faces: each new road (left-first,
    right-first, alternating) in each colour scene, with its own start heading and noise seed."""
    rng = rng_for(cfg, STREAM_ENVIRONMENTS, generation)
    env_cfg = cfg.environments
    envs = []
    for r in range(env_cfg.roads_per_generation):
        road = random_road(rng, env_cfg.tiles, env_cfg.bound_deg, "left" if r % 2 == 0 else "right")
        for scene in env_cfg.scenes:
            heading = road.headings[0] + math.radians(rng.uniform(-env_cfg.start_heading_deg, env_cfg.start_heading_deg))
            seed = int(rng.integers(0, 2**63 - 1))
            envs.append(Environment(colour_scene(scene, env_cfg.texture_seed), road, heading, seed))
    return envs


@dataclass
class RunState:
    """What a checkpoint holds."""

    next_generation: int
    population: np.ndarray
    records: list[dict] = field(default_factory=list)
    best_genomes: list[np.ndarray] = field(default_factory=list)


def record_columns(cfg: ExperimentConfig) -> list[str]:
    cols = ["generation", "best_fitness", "mean_fitness", "std_fitness", "median_fitness", "worst_fitness", "best_index"]
    cols += [f"best_scene{s}_fitness" for s in cfg.environments.scenes]
    cols += ["nonfinite_trials", "seconds"]
    return cols


def run_generation(cfg: ExperimentConfig, generation: int, population: np.ndarray, map_buffer: MapBuffer | None = None):
    """Evaluate ``population`` on the generation's environments: (individual fitness, results, environments).
    ``map_buffer``: reusable storage for the generation's world maps (see :class:`MapBuffer`)."""
    envs = draw_environments(cfg, generation)
    engine = TrialEngine(envs, trial_settings(cfg), cfg.camera, map_buffer)
    results = engine.run(population)
    return results.individual_fitness(), results, envs


def _atomic_write_bytes(path: Path, data: bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def _csv_text(columns: list[str], records: list[dict]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n")
    w.writeheader()
    for r in records:
        w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in r.items()})
    return buf.getvalue()


def save_checkpoint(out: Path, cfg: ExperimentConfig, state: RunState) -> None:
    """Write the checkpoint, generations.csv and best_genomes.npy, each atomically (temp + rename).
    The checkpoint goes last: whatever it says was done is already on disk in the other two."""
    _atomic_write_bytes(out / GENERATIONS_FILE, _csv_text(record_columns(cfg), state.records).encode())
    buf = io.BytesIO()
    np.save(buf, np.array(state.best_genomes).reshape(-1, N_GENES))
    _atomic_write_bytes(out / BEST_GENOMES_FILE, buf.getvalue())
    buf = io.BytesIO()
    np.savez(
        buf, next_generation=state.next_generation, population=state.population,
        records=np.array([[r[c] for c in record_columns(cfg)] for r in state.records], dtype=np.float64).reshape(len(state.records), -1),
        best_genomes=np.array(state.best_genomes).reshape(-1, N_GENES),
    )
    _atomic_write_bytes(out / CHECKPOINT_FILE, buf.getvalue())


def load_checkpoint(out: Path, cfg: ExperimentConfig) -> RunState:
    path = out / CHECKPOINT_FILE
    try:
        with np.load(path) as z:
            cols = record_columns(cfg)
            records = []
            for row in z["records"]:
                rec = dict(zip(cols, row.tolist()))
                for c in ("generation", "best_index", "nonfinite_trials"):
                    rec[c] = int(rec[c])
                records.append(rec)
            return RunState(int(z["next_generation"]), z["population"].copy(), records, list(z["best_genomes"]))
    except FileNotFoundError:
        raise RunDirError(f"{path}: no checkpoint to resume from (was this run started?)") from None
    except (OSError, KeyError, ValueError) as e:
        raise RunDirError(f"{path}: unreadable checkpoint ({e})") from None


def prepare_run_dir(out: Path, cfg: ExperimentConfig | None, resume: bool, generations: int | None = None) -> tuple[ExperimentConfig, RunState]:
    """Create a run directory for ``cfg``, or with ``resume`` reopen one (its saved config rules;
    ``generations`` may extend it). Returns the config to use and the state to continue from."""
    cfg_path = out / CONFIG_FILE
    if resume:
        if not cfg_path.exists():
            raise RunDirError(f"{out}: cannot resume: no {CONFIG_FILE} (not a run directory)")
        saved = load_config(cfg_path)
        if cfg is not None and dataclasses.replace(cfg, generations=saved.generations) != saved:
            raise RunDirError(f"{out}: the run was started with another config; resume it without --config/--seed")
        if generations is not None and generations != saved.generations:
            done = len(read_generations(out)) if (out / GENERATIONS_FILE).exists() else 0
            if generations < done:
                raise RunDirError(f"{out}: cannot shorten the run to {generations} generations: {done} are done")
            saved = dataclasses.replace(saved, generations=generations)
            _atomic_write_bytes(cfg_path, config_to_toml(saved).encode())
        if not (out / CHECKPOINT_FILE).exists():
            return saved, RunState(0, initial_population(rng_for(saved, STREAM_INITIAL, 0), saved.ga, N_GENES))
        return saved, load_checkpoint(out, saved)
    if cfg is None:
        raise ValueError("a new run needs a config")
    if generations is not None:
        cfg = dataclasses.replace(cfg, generations=generations)
    if (out / CHECKPOINT_FILE).exists():
        raise RunDirError(f"{out}: already holds a run; use --resume to continue it or choose another --out")
    out.mkdir(parents=True, exist_ok=True)
    _atomic_write_bytes(cfg_path, config_to_toml(cfg).encode())
    return cfg, RunState(0, initial_population(rng_for(cfg, STREAM_INITIAL, 0), cfg.ga, N_GENES))


def evolve(cfg: ExperimentConfig | None, out: str | Path, resume: bool = False, generations: int | None = None,
           on_generation: Callable[[dict, int], None] | None = None) -> RunState:
    """Run the evolution of ``cfg`` in directory ``out``, or continue the one there (``resume``;
    ``cfg`` may then be None). ``on_generation(record, total)`` is called after each generation."""
    out = Path(out)
    cfg, state = prepare_run_dir(out, cfg, resume, generations)
    if cfg.run.threads:
        numba.set_num_threads(min(cfg.run.threads, numba.config.NUMBA_NUM_THREADS))
    last_save = time.monotonic()
    scene_ids = list(cfg.environments.scenes)
    map_buffer = MapBuffer()  # one generation's maps at a time: each build reuses the last one's memory
    while state.next_generation < cfg.generations:
        g = state.next_generation
        t0 = time.perf_counter()
        fitness, results, envs = run_generation(cfg, g, state.population, map_buffer)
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
        state.best_genomes.append(state.population[best].copy())
        state.population = next_generation(rng_for(cfg, STREAM_BREEDING, g), state.population, fitness, cfg.ga)
        state.next_generation = g + 1
        rec["seconds"] = time.perf_counter() - t0
        state.records.append(rec)
        done = state.next_generation >= cfg.generations
        if done or time.monotonic() - last_save >= cfg.run.checkpoint_seconds:
            save_checkpoint(out, cfg, state)
            last_save = time.monotonic()
        if on_generation:
            on_generation(rec, cfg.generations)
    return state


def read_generations(run_dir: str | Path) -> list[dict]:
    """Rows of a run's generations.csv as dicts of floats (generation as int)."""
    path = Path(run_dir) / GENERATIONS_FILE
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except FileNotFoundError:
        raise RunDirError(f"{path}: missing (not a run directory, or the run has not saved yet)") from None
    return [{k: (int(v) if k in ("generation", "best_index", "nonfinite_trials") else float(v)) for k, v in r.items()} for r in rows]


def load_best_genomes(run_dir: str | Path) -> np.ndarray:
    path = Path(run_dir) / BEST_GENOMES_FILE
    try:
        g = np.load(path)
    except FileNotFoundError:
        raise RunDirError(f"{path}: missing (not a run directory, or the run has not saved yet)") from None
    if g.ndim != 2 or g.shape[1] != N_GENES:
        raise RunDirError(f"{path}: expected an array (generations, {N_GENES}), got {g.shape}")
    return g
