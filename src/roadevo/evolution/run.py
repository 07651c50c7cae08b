"""An evolutionary run: the generation loop, its records, and atomic checkpoints.

Every random draw of generation g comes from a generator seeded by
(seed, stream, g) through ``SeedSequence``: the optimiser's start, the
environments of each generation, its ``tell`` (the GA's breeding) and its ``ask``.
A run's state is therefore just (next generation, the population it evaluates, the
optimiser's state arrays, records), and resuming from a checkpoint continues exactly
where an uninterrupted run would have been, whichever optimiser (:mod:`roadevo.optim`).
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import io
import math
import os
import sys
import time
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numba
import numpy as np

from roadevo.config import ExperimentConfig, config_to_toml, load_config
from roadevo.controller.ctrnn import N_GENES
from roadevo.errors import RunDirError
from roadevo.optim import Optimizer, get_optimizer
from roadevo.optim.ga_operators import rank
from roadevo.scene.road import random_road
from roadevo.scene.scenes import colour_scene
from roadevo.scene.world_map import MapBuffer
from roadevo.trial.engine import Environment, TrialEngine, TrialSettings

STREAM_INITIAL, STREAM_ENVIRONMENTS, STREAM_BREEDING, STREAM_ASK = 0, 1, 2, 3
"""Generator streams: the optimiser's ``init``, the environments, its ``tell``, its ``ask``."""

CONFIG_FILE = "config.toml"
GENERATIONS_FILE = "generations.csv"
BEST_GENOMES_FILE = "best_genomes.npy"
CHECKPOINT_FILE = "checkpoint.npz"
RUN_DIR_PREFIX = "seed-"
"""A run directory's name is the prefix and the run's seed (``seed-S``), as ``evolve --runs`` and campaigns name them."""


def run_dir_name(seed: int) -> str:
    """The name of seed ``seed``'s run directory: ``seed-S``."""
    return f"{RUN_DIR_PREFIX}{seed}"


def require_run_dir(path: str | Path, needs: str = GENERATIONS_FILE) -> Path:
    """``path`` as a Path when it is a run directory holding the file ``needs``; otherwise
    RunDirError naming the path and what is missing (every command's one message for it)."""
    p = Path(path)
    if not p.is_dir():
        raise RunDirError(f"{p}: no such run directory")
    if not (p / needs).is_file():
        unsaved = "" if needs == CONFIG_FILE else ", or the run has not saved yet"
        raise RunDirError(f"{p}: no {needs} (not a run directory{unsaved})")
    return p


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
    """The genomes generation ``next_generation`` evaluates (the optimiser's last ``ask``)."""
    records: list[dict] = field(default_factory=list)
    best_genomes: list[np.ndarray] = field(default_factory=list)
    optimizer_state: dict[str, np.ndarray] = field(default_factory=dict)
    """The optimiser's state after that ``ask`` (saved as ``optimizer.KEY`` in the checkpoint)."""


OPTIMIZER_PREFIX = "optimizer."


def initial_state(cfg: ExperimentConfig) -> RunState:
    """Generation 0 of a run: the optimiser started and asked for its first population."""
    opt = get_optimizer(cfg.optimizer.name)
    params = opt.params_of(cfg)
    state = opt.init(rng=rng_for(cfg, STREAM_INITIAL, 0), params=params, n_genes=N_GENES)
    population, state = opt.ask(rng=rng_for(cfg, STREAM_ASK, 0), state=state, params=params)
    return RunState(0, population, optimizer_state=state)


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


CHECKPOINT_PREV_FILE = "checkpoint.prev.npz"
"""The checkpoint before the latest: a damaged latest one falls back to it."""
CHECKPOINT_DAMAGED_FILE = "checkpoint.damaged.npz"
"""Where a damaged latest checkpoint is moved once the previous one took over (kept for inspection)."""
_CHECKPOINT_ARRAYS = ("next_generation", "population", "records", "best_genomes")


def _checkpoint_checksum(arrays: dict[str, np.ndarray]) -> str:
    """SHA-256 over the checkpoint's arrays (name, dtype, shape and bytes of each): catches damage
    that still reads as a valid zip and array, such as bytes overwritten in place."""
    h = hashlib.sha256()
    for name in (*_CHECKPOINT_ARRAYS, *sorted(k for k in arrays if k.startswith(OPTIMIZER_PREFIX))):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}:{a.dtype.str}:{a.shape};".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def save_checkpoint(out: Path, cfg: ExperimentConfig, state: RunState) -> None:
    """Write generations.csv, best_genomes.npy and the checkpoint, each atomically (temp + rename).
    The checkpoint goes last: whatever it says was done is already on disk in the other two.

    The checkpoint being replaced becomes checkpoint.prev.npz, so a latest checkpoint damaged
    later (disk, copy, hand) costs only the generations since the one before it."""
    _atomic_write_bytes(out / GENERATIONS_FILE, _csv_text(record_columns(cfg), state.records).encode())
    buf = io.BytesIO()
    np.save(buf, np.array(state.best_genomes).reshape(-1, N_GENES))
    _atomic_write_bytes(out / BEST_GENOMES_FILE, buf.getvalue())
    arrays = {
        "next_generation": np.array(state.next_generation, dtype=np.int64),
        "population": np.asarray(state.population),
        "records": np.array([[r[c] for c in record_columns(cfg)] for r in state.records], dtype=np.float64).reshape(len(state.records), -1),
        "best_genomes": np.array(state.best_genomes).reshape(-1, N_GENES),
        **{OPTIMIZER_PREFIX + k: v for k, v in state.optimizer_state.items()},
    }
    buf = io.BytesIO()
    np.savez(buf, **arrays, checksum=np.array(_checkpoint_checksum(arrays)))
    latest, tmp = out / CHECKPOINT_FILE, out / (CHECKPOINT_FILE + ".tmp")
    with open(tmp, "wb") as f:
        f.write(buf.getvalue())
        f.flush()
        os.fsync(f.fileno())
    # a kill between these two renames leaves only the previous checkpoint, which load_checkpoint takes
    if latest.exists():
        os.replace(latest, out / CHECKPOINT_PREV_FILE)
    os.replace(tmp, latest)


def _read_checkpoint(path: Path, cfg: ExperimentConfig, csv_rows: list[dict] | None) -> RunState:
    """One checkpoint file, validated; RunDirError naming the file and the problem otherwise.
    ``csv_rows``: the run's generations.csv (None when it is missing)."""
    cols = record_columns(cfg)
    try:
        with np.load(path, allow_pickle=False) as z:
            missing = [k for k in _CHECKPOINT_ARRAYS if k not in z.files]
            if missing:
                raise RunDirError(f"{path}: damaged checkpoint: no '{missing[0]}' array")
            arrays = {k: z[k] for k in _CHECKPOINT_ARRAYS}
            arrays.update({k: z[k] for k in z.files if k.startswith(OPTIMIZER_PREFIX)})
            checksum = str(z["checksum"]) if "checksum" in z.files else None
    except RunDirError:
        raise
    except FileNotFoundError:
        raise RunDirError(f"{path}: missing") from None
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error) as e:
        raise RunDirError(f"{path}: damaged checkpoint, not a readable .npz ({type(e).__name__}: {e})") from None
    if checksum is None:
        # checkpoints written before checksums existed: still checked below for shape and range
        print(f"roadevo: warning: {path}: no checksum (written by an older roadevo); checked for shape and range only",
              file=sys.stderr)
    elif checksum != _checkpoint_checksum(arrays):
        raise RunDirError(f"{path}: damaged checkpoint: checksum mismatch (its arrays were changed after it was written)")
    g = arrays["next_generation"]
    if g.shape != () or g.dtype.kind not in "iu":
        raise RunDirError(f"{path}: damaged checkpoint: 'next_generation' must be one integer, got {g.dtype} {g.shape}")
    n = int(g)
    if not 0 <= n <= cfg.generations:
        raise RunDirError(f"{path}: checkpoint at generation {n} does not fit the run's {cfg.generations} generations (config.toml)")
    population, population_key = _population_size(cfg)
    expected = {"population": (population, N_GENES), "records": (n, len(cols)), "best_genomes": (n, N_GENES)}
    for name, shape in expected.items():
        if arrays[name].shape != shape:
            raise RunDirError(f"{path}: checkpoint '{name}' has shape {arrays[name].shape}, expected {shape} "
                              f"(generation {n}, {population_key} {population} in config.toml)")
    for name in ("population", "best_genomes"):
        a = arrays[name]
        bad = ~np.isfinite(a) | (a < 0) | (a > 1)
        if bad.any():
            i, j = np.argwhere(bad)[0]
            raise RunDirError(f"{path}: checkpoint '{name}' row {i} gene {j} = {float(a[i, j])!r}: genes must be finite and in [0, 1]")
    if n and not np.array_equal(arrays["records"][:, 0], np.arange(n)):
        raise RunDirError(f"{path}: checkpoint records are not generations 0..{n - 1}")
    if n:
        # generations.csv is written before the checkpoint: it holds at least the checkpoint's rows, the same ones
        if csv_rows is None:
            raise RunDirError(f"{path}: the checkpoint records {n} generations but {GENERATIONS_FILE} is missing")
        if len(csv_rows) < n:
            raise RunDirError(f"{path}: the checkpoint records {n} generations but {GENERATIONS_FILE} has only {len(csv_rows)} rows")
        try:
            written = np.array([[r[c] for c in cols] for r in csv_rows[:n]], dtype=np.float64)
        except KeyError as e:
            raise RunDirError(f"{path.parent / GENERATIONS_FILE}: no column {e}") from None
        if not np.array_equal(written, arrays["records"], equal_nan=True):
            row = int(np.flatnonzero(~np.all((written == arrays["records"]) | (np.isnan(written) & np.isnan(arrays["records"])), axis=1))[0])
            raise RunDirError(f"{path}: generation {row} differs between the checkpoint and {GENERATIONS_FILE} (files from different runs?)")
    records = []
    for row in arrays["records"]:
        rec = dict(zip(cols, row.tolist()))
        for c in ("generation", "best_index", "nonfinite_trials"):
            rec[c] = int(rec[c])
        records.append(rec)
    optimizer_state = {k[len(OPTIMIZER_PREFIX):]: v.copy() for k, v in arrays.items() if k.startswith(OPTIMIZER_PREFIX)}
    return RunState(n, arrays["population"].copy(), records, list(arrays["best_genomes"]), optimizer_state)


def _population_size(cfg: ExperimentConfig) -> tuple[int, str]:
    """Genomes per generation of the run's optimiser, and the config key that sets it."""
    name = cfg.optimizer.name
    key = "ga.population" if name == "ga" else f"optimizer.{name.replace('-', '_')}.population"
    opt = get_optimizer(name)
    return opt.population_size(opt.params_of(cfg)), key


def load_checkpoint(out: Path, cfg: ExperimentConfig) -> RunState:
    """The latest valid checkpoint of run directory ``out``: checkpoint.npz or, when that one is
    damaged or missing, checkpoint.prev.npz (said on stderr; the damaged file is kept as
    checkpoint.damaged.npz). RunDirError naming each file and its problem when neither is usable."""
    out = Path(out)
    latest, prev = out / CHECKPOINT_FILE, out / CHECKPOINT_PREV_FILE
    csv_rows = read_generations(out) if (out / GENERATIONS_FILE).exists() else None
    try:
        return _read_checkpoint(latest, cfg, csv_rows)
    except RunDirError as e:
        problem = str(e)
    if not prev.exists():
        if not latest.exists():
            raise RunDirError(f"{latest}: no checkpoint to resume from (was this run started?)")
        raise RunDirError(f"{problem}; no {CHECKPOINT_PREV_FILE} to fall back to: the run cannot be resumed exactly "
                          f"(move {out} away to start it again)")
    try:
        state = _read_checkpoint(prev, cfg, csv_rows)
    except RunDirError as e:
        raise RunDirError(f"{out}: no usable checkpoint: {problem}; {e}") from None
    if latest.exists():
        os.replace(latest, out / CHECKPOINT_DAMAGED_FILE)  # so the next save keeps the good previous one
        kept = f" (kept as {CHECKPOINT_DAMAGED_FILE})"
    else:
        kept = ""
    print(f"roadevo: {problem}{kept}; resuming from {prev} at generation {state.next_generation}", file=sys.stderr)
    return state


def _generations_done(out: Path) -> int:
    return len(read_generations(out)) if (out / GENERATIONS_FILE).exists() else 0


def prepare_run_dir(out: Path, cfg: ExperimentConfig | None, resume: bool, generations: int | None = None) -> tuple[ExperimentConfig, RunState]:
    """Create a run directory for ``cfg``, or with ``resume`` reopen one (its saved config rules;
    ``generations`` may extend it). Returns the config to use and the state to continue from.

    Resuming without any checkpoint starts from generation 0 only when nothing was recorded
    (a run killed before its first save); otherwise generations.csv holds work the directory
    can no longer continue exactly, and the run is refused rather than silently restarted."""
    cfg_path = out / CONFIG_FILE
    if resume:
        require_run_dir(out, CONFIG_FILE)
        saved = load_config(cfg_path)
        if cfg is not None and dataclasses.replace(cfg, generations=saved.generations) != saved:
            raise RunDirError(f"{out}: the run was started with another config; resume it without --config/--seed")
        if generations is not None and generations != saved.generations:
            done = _generations_done(out)
            if generations < done:
                raise RunDirError(f"{out}: cannot shorten the run to {generations} generations: {done} are done")
            saved = dataclasses.replace(saved, generations=generations)
            _atomic_write_bytes(cfg_path, config_to_toml(saved).encode())
        if not (out / CHECKPOINT_FILE).exists() and not (out / CHECKPOINT_PREV_FILE).exists():
            done = _generations_done(out)
            if done:
                raise RunDirError(f"{out / CHECKPOINT_FILE}: missing, but {GENERATIONS_FILE} records {done} generations: "
                                  f"the run cannot be resumed exactly (move {out} away to start it again)")
            return saved, initial_state(saved)
        return saved, load_checkpoint(out, saved)
    if cfg is None:
        raise ValueError("a new run needs a config")
    if generations is not None:
        cfg = dataclasses.replace(cfg, generations=generations)
    if (out / CHECKPOINT_FILE).exists() or (out / CHECKPOINT_PREV_FILE).exists():
        raise RunDirError(f"{out}: already holds a run; use --resume to continue it or choose another --out")
    out.mkdir(parents=True, exist_ok=True)
    _atomic_write_bytes(cfg_path, config_to_toml(cfg).encode())
    return cfg, initial_state(cfg)


def evolve(cfg: ExperimentConfig | None, out: str | Path, resume: bool = False, generations: int | None = None,
           on_generation: Callable[[dict, int], None] | None = None) -> RunState:
    """Run the evolution of ``cfg`` in directory ``out``, or continue the one there (``resume``;
    ``cfg`` may then be None). ``on_generation(record, total)`` is called after each generation.
    The optimiser is ``cfg.optimizer.name`` (:mod:`roadevo.optim`)."""
    out = Path(out)
    if cfg is not None:
        get_optimizer(cfg.optimizer.name)  # a missing optional library fails before the run directory exists
    cfg, state = prepare_run_dir(out, cfg, resume, generations)
    opt = get_optimizer(cfg.optimizer.name)
    params = opt.params_of(cfg)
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
        state.population, state.optimizer_state = _tell_ask(opt, params, cfg, g, state, fitness)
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


def _tell_ask(opt: Optimizer, params, cfg: ExperimentConfig, g: int, state: RunState, fitness: np.ndarray):
    """Tell the optimiser generation ``g``'s fitness, ask it for generation g + 1's genomes."""
    told = opt.tell(rng=rng_for(cfg, STREAM_BREEDING, g), state=state.optimizer_state, population=state.population,
                    fitness=fitness, params=params)
    return opt.ask(rng=rng_for(cfg, STREAM_ASK, g + 1), state=told, params=params)


def read_generations(run_dir: str | Path) -> list[dict]:
    """Rows of a run's generations.csv as dicts of floats (generation as int)."""
    path = require_run_dir(run_dir, GENERATIONS_FILE) / GENERATIONS_FILE
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    try:
        return [{k: (int(v) if k in ("generation", "best_index", "nonfinite_trials") else float(v)) for k, v in r.items()} for r in rows]
    except (TypeError, ValueError) as e:
        raise RunDirError(f"{path}: damaged: a row does not hold numbers in every column ({e})") from None


def load_best_genomes(run_dir: str | Path) -> np.ndarray:
    path = require_run_dir(run_dir, BEST_GENOMES_FILE) / BEST_GENOMES_FILE
    g = np.load(path)
    if g.ndim != 2 or g.shape[1] != N_GENES:
        raise RunDirError(f"{path}: expected an array (generations, {N_GENES}), got {g.shape}")
    return g
