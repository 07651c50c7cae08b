"""The run-directory format: the files a run writes, atomic checkpoints, and reading them back.

A run directory holds ``config.toml`` (the resolved config, written when the run starts),
``generations.csv`` (one record per generation), ``best_genomes.npy`` (the best genome of each
generation), ``checkpoint.npz`` (with the one before it, ``checkpoint.prev.npz``) and
``provenance.json`` (the machine and libraries of each session that evolved it); while a
process writes the run it holds ``run.lock`` (:func:`run_lock`). A run
kept small for the repository may hold ``best_genomes.kept.npz`` instead of
``best_genomes.npy``: the best genomes of chosen generations only (:func:`keep_best_genomes`),
since its config.toml evolves all of them again, bit for bit. This
module owns every one of those names; the generation loop (:mod:`roadevo.evolution.run`) and
everything that reads runs use them from here.
"""

from __future__ import annotations

import csv
import datetime
import hashlib
import importlib.util
import io
import json
import os
import socket
import sys
import zipfile
import zlib
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from roadevo.config import ExperimentConfig
from roadevo.controller.ctrnn import GENOME_LENGTHS, GENOME_LENGTHS_TEXT
from roadevo.errors import RunDirError
from roadevo.optim import get_optimizer

CONFIG_FILE = "config.toml"
GENERATIONS_FILE = "generations.csv"
BEST_GENOMES_FILE = "best_genomes.npy"
KEPT_BEST_GENOMES_FILE = "best_genomes.kept.npz"
"""Best genomes of some generations only: arrays ``generations`` (ascending), ``genomes``
(one row each) and ``n_generations`` (the run's length)."""
CHECKPOINT_FILE = "checkpoint.npz"
CHECKPOINT_PREV_FILE = "checkpoint.prev.npz"
"""The checkpoint before the latest: a damaged latest one falls back to it."""
CHECKPOINT_DAMAGED_FILE = "checkpoint.damaged.npz"
"""Where a damaged latest checkpoint is moved once the previous one took over (kept for inspection)."""
PROVENANCE_FILE = "provenance.json"
"""``{"sessions": [...]}``: one entry per session that evolved the run (its start, a resume, an
extension), each ``from_generation``, ``started_utc`` and :func:`roadevo.provenance.machine_record`."""
PROVENANCE_DAMAGED_FILE = "provenance.damaged.json"
"""Where an unreadable provenance file is moved before a new one is begun (said on stderr)."""
LOCK_FILE = "run.lock"
"""Locked by the process that writes the run (:func:`run_lock`), with its pid, host and start
in it; removed when it is done (a killed process leaves it, unlocked and harmless)."""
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


_HAS_FLOCK = importlib.util.find_spec("fcntl") is not None
_HELD_LOCKS: set[Path] = set()
"""Run directories whose lock this process holds (a nested :func:`run_lock` of one of them takes nothing)."""


def _try_lock(fd: int) -> bool:
    import fcntl

    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    return True


@contextmanager
def run_lock(out: str | Path, *, create: bool):
    """Hold run directory ``out``'s lock for the block: RunDirError naming the process that holds
    it otherwise. Two processes evolving one run (a campaign started twice, a resume beside the
    run it resumes) would interleave their checkpoints, and neither could be trusted after.
    The operating system drops the lock when its process dies, so a kill leaves nothing to
    clean; nested blocks in one process (a campaign's run, then its evolution) share it.
    Where the system has no ``flock`` (Windows) no lock is taken.

    ``create``: the directory of a new run is made when missing; otherwise ``out`` must be a
    run directory already (:func:`require_run_dir`, for its config.toml)."""
    out = Path(out).absolute()
    if create:
        out.mkdir(parents=True, exist_ok=True)
    else:
        require_run_dir(out, CONFIG_FILE)
    if not _HAS_FLOCK or out in _HELD_LOCKS:
        yield
        return
    path = out / LOCK_FILE
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        if not _try_lock(fd):
            os.lseek(fd, 0, os.SEEK_SET)
            holder = os.read(fd, 1000).decode(errors="replace").strip() or "pid unknown"
            os.close(fd)
            raise RunDirError(f"{out}: another process is writing this run ({holder}; lock {path}); wait for it "
                              f"to finish or stop it, then run this again")
        try:
            same = os.path.samestat(os.fstat(fd), os.stat(path))
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)  # its holder removed the file as we opened it: lock the one now there
    started = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    os.ftruncate(fd, 0)
    os.write(fd, f"pid {os.getpid()} on {socket.gethostname()}, since {started}\n".encode())
    _HELD_LOCKS.add(out)
    try:
        yield
    finally:
        _HELD_LOCKS.discard(out)
        try:
            os.unlink(path)  # while still locked: a process that opened the old file then retries on a new one
        except FileNotFoundError:
            pass  # the block moved or removed the run directory itself
        os.close(fd)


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


def record_columns(cfg: ExperimentConfig) -> list[str]:
    cols = ["generation", "best_fitness", "mean_fitness", "std_fitness", "median_fitness", "worst_fitness", "best_index"]
    cols += [f"best_scene{s}_fitness" for s in cfg.environments.scenes]
    cols += ["nonfinite_trials", "seconds"]
    return cols


def atomic_write_bytes(path: Path, data: bytes) -> None:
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
    atomic_write_bytes(out / GENERATIONS_FILE, _csv_text(record_columns(cfg), state.records).encode())
    buf = io.BytesIO()
    n_genes = cfg.n_genes
    np.save(buf, np.array(state.best_genomes).reshape(-1, n_genes))
    atomic_write_bytes(out / BEST_GENOMES_FILE, buf.getvalue())
    arrays = {
        "next_generation": np.array(state.next_generation, dtype=np.int64),
        "population": np.asarray(state.population),
        "records": np.array([[r[c] for c in record_columns(cfg)] for r in state.records], dtype=np.float64).reshape(len(state.records), -1),
        "best_genomes": np.array(state.best_genomes).reshape(-1, n_genes),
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
    n_genes = cfg.n_genes
    expected = {"population": (population, n_genes), "records": (n, len(cols)), "best_genomes": (n, n_genes)}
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


def read_provenance(out: Path) -> list[dict]:
    """The sessions recorded in run directory ``out``'s provenance file ([] without one; runs made
    before roadevo recorded it have none). RunDirError naming the file when it is unreadable."""
    path = Path(out) / PROVENANCE_FILE
    if not path.exists():
        return []
    try:
        sessions = json.loads(path.read_text())["sessions"]
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise RunDirError(f"{path}: not a provenance file ({type(e).__name__}: {e}); expected "
                          '{"sessions": [...]}') from None
    if not (isinstance(sessions, list) and all(isinstance(x, dict) for x in sessions)):
        raise RunDirError(f"{path}: 'sessions' must be a list of objects")
    return sessions


def record_session(out: Path, from_generation: int) -> None:
    """Add this session (it evolves the run on from ``from_generation``) to ``out``'s provenance
    file. An unreadable file is kept as provenance.damaged.json, said on stderr, and a new one
    begun: the record of machines must not stop the run."""
    from roadevo.provenance import machine_record

    out = Path(out)
    try:
        sessions = read_provenance(out)
    except RunDirError as e:
        os.replace(out / PROVENANCE_FILE, out / PROVENANCE_DAMAGED_FILE)
        print(f"roadevo: {e}; kept as {PROVENANCE_DAMAGED_FILE}, a new one begun", file=sys.stderr)
        sessions = []
    started = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    sessions.append({"from_generation": int(from_generation), "started_utc": started, **machine_record()})
    atomic_write_bytes(out / PROVENANCE_FILE, (json.dumps({"sessions": sessions}, indent=1) + "\n").encode())


def has_checkpoint(out: Path) -> bool:
    """Whether run directory ``out`` holds a checkpoint to resume from (latest or previous)."""
    return (Path(out) / CHECKPOINT_FILE).exists() or (Path(out) / CHECKPOINT_PREV_FILE).exists()


def archived_state(out: Path, cfg: ExperimentConfig) -> RunState | None:
    """The state of a finished run whose checkpoints were deleted to keep it small (committed
    results, say): generations.csv and best_genomes.npy hold all ``cfg.generations``, and no
    checkpoint is left. It has no population, so it can be post-evaluated but not extended.
    None for any other run directory."""
    out = Path(out)
    if has_checkpoint(out):
        return None
    if not (out / GENERATIONS_FILE).exists() or not has_best_genomes(out):
        return None
    records = read_generations(out)
    best = load_best_genomes(out)
    if len(records) != cfg.generations or best.shape[0] != cfg.generations:
        return None
    if [r["generation"] for r in records] != list(range(cfg.generations)):
        raise RunDirError(f"{out / GENERATIONS_FILE}: damaged: its generations are not 0..{cfg.generations - 1} in order")
    if best.shape[1] != cfg.n_genes:
        raise RunDirError(f"{out}: its best genomes have {best.shape[1]} genes, but its config.toml's networks have "
                          f"{cfg.n_genes} (trial.reversal_neuron = {str(cfg.trial.reversal_neuron).lower()})")
    return RunState(next_generation=cfg.generations, population=np.empty((0, best.shape[1])), records=records, best_genomes=list(best))


def read_generations(run_dir: str | Path) -> list[dict]:
    """Rows of a run's generations.csv as dicts of floats (generation as int)."""
    path = require_run_dir(run_dir, GENERATIONS_FILE) / GENERATIONS_FILE
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    try:
        return [{k: (int(v) if k in ("generation", "best_index", "nonfinite_trials") else float(v)) for k, v in r.items()} for r in rows]
    except (TypeError, ValueError) as e:
        raise RunDirError(f"{path}: damaged: a row does not hold numbers in every column ({e})") from None


def has_best_genomes(run_dir: str | Path) -> bool:
    """Whether ``run_dir`` holds best genomes, all of them or the kept ones."""
    p = Path(run_dir)
    return (p / BEST_GENOMES_FILE).is_file() or (p / KEPT_BEST_GENOMES_FILE).is_file()


def load_best_genomes(run_dir: str | Path) -> np.ndarray:
    """The best genome of every generation, (generations, genes), from best_genomes.npy or, when
    only best_genomes.kept.npz is there, with NaN rows for the generations it did not keep
    (:func:`best_genome_of` says so by name when one of those is asked for)."""
    p = Path(run_dir)
    if not (p / BEST_GENOMES_FILE).is_file() and (p / KEPT_BEST_GENOMES_FILE).is_file():
        return _load_kept_best_genomes(p / KEPT_BEST_GENOMES_FILE)
    path = require_run_dir(run_dir, BEST_GENOMES_FILE) / BEST_GENOMES_FILE
    g = np.load(path)
    if g.ndim != 2 or g.shape[1] not in GENOME_LENGTHS:
        raise RunDirError(f"{path}: expected an array (generations, genes) with {GENOME_LENGTHS_TEXT}, got {g.shape}")
    return g


def _load_kept_best_genomes(path: Path) -> np.ndarray:
    try:
        with np.load(path, allow_pickle=False) as z:
            missing = [k for k in ("generations", "genomes", "n_generations") if k not in z.files]
            if missing:
                raise RunDirError(f"{path}: no array '{missing[0]}' (expected generations, genomes, n_generations)")
            generations, genomes, n = z["generations"], z["genomes"], z["n_generations"]
    except RunDirError:
        raise
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error) as e:
        raise RunDirError(f"{path}: damaged, not a readable .npz ({type(e).__name__}: {e})") from None
    if (n.shape != () or generations.ndim != 1 or genomes.ndim != 2 or genomes.shape[0] != generations.size
            or genomes.shape[1] not in GENOME_LENGTHS):
        raise RunDirError(f"{path}: expected generations (k,), genomes (k, genes) with {GENOME_LENGTHS_TEXT} and one "
                          f"n_generations, got {generations.shape}, {genomes.shape} and {n.shape}")
    n = int(n)
    if generations.size and (np.any(np.diff(generations) <= 0) or generations[0] < 0 or generations[-1] >= n):
        raise RunDirError(f"{path}: 'generations' must rise strictly within 0..{n - 1}")
    full = np.full((n, genomes.shape[1]), np.nan)
    full[generations] = genomes
    return full


def best_genome_of(genomes: np.ndarray, generation: int, run_dir: str | Path) -> np.ndarray:
    """Row ``generation`` of :func:`load_best_genomes`; RunDirError when the run kept only some
    generations and not this one, naming how to get it back."""
    row = genomes[generation]
    if np.isnan(row).all():
        raise RunDirError(f"{Path(run_dir) / KEPT_BEST_GENOMES_FILE}: generation {generation}'s best genome was not kept "
                          f"(only some generations' were, to keep the run small); evolve the run again from its "
                          f"{CONFIG_FILE} (roadevo evolve --config {Path(run_dir) / CONFIG_FILE} --out DIR) to get every "
                          f"generation's, bit for bit")
    return row


def keep_best_genomes(run_dir: str | Path, generations) -> Path:
    """Write best_genomes.kept.npz beside best_genomes.npy with the best genomes of ``generations``
    only; the full file is left in place (a repository commits the kept one). Returns its path."""
    p = Path(run_dir)
    full = load_best_genomes(p)
    if np.isnan(full).any():
        raise RunDirError(f"{p / BEST_GENOMES_FILE}: needed to keep generations, but the run holds only kept ones")
    chosen = np.array(sorted(set(int(g) for g in generations)), dtype=np.int64)
    if chosen.size and not (0 <= chosen[0] and chosen[-1] < full.shape[0]):
        raise RunDirError(f"{p}: cannot keep generations {chosen[0]}..{chosen[-1]}: the run has 0..{full.shape[0] - 1}")
    buf = io.BytesIO()
    np.savez_compressed(buf, generations=chosen, genomes=full[chosen], n_generations=np.array(full.shape[0], dtype=np.int64))
    atomic_write_bytes(p / KEPT_BEST_GENOMES_FILE, buf.getvalue())
    return p / KEPT_BEST_GENOMES_FILE
