"""Independent evolutionary runs, as the paper's ten: seeds SEED, SEED+1, … each in OUT/seed-S.

With more than one run, two worker processes evolve runs side by side, each on one Numba
thread: both cores stay busy through the serial parts of every generation (drawing roads,
Python bookkeeping, breeding), where one two-threaded run would leave a core idle, and the
two runs do not compete for threads. Results do not depend on the number of threads (see
:mod:`roadevo.evolution.engine`), so a run made here is bit-identical to the same seed run
alone.

This module imports nothing that loads Numba at import time: a worker unpickles its task
functions from here, and must set ``NUMBA_NUM_THREADS`` before Numba reads it. For the same
reason configs travel to workers as plain dicts.
"""

from __future__ import annotations

import multiprocessing
import os
import queue as queue_module
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from roadevo.config import ExperimentConfig

WORKERS = 2
"""Worker processes when there is more than one run (the machine has two cores)."""


@dataclass(frozen=True)
class RunSummary:
    seed: int
    out: Path
    generations: int
    last_best_fitness: float
    best_fitness: float
    best_generation: int
    threads: int
    """Numba threads the run used."""


def _summary(seed: int, out: Path, records: list[dict]) -> RunSummary:
    import numba

    best = max(records, key=lambda r: r["best_fitness"]) if records else None
    return RunSummary(seed, out, len(records), records[-1]["best_fitness"] if records else float("nan"),
                      best["best_fitness"] if best else float("nan"), best["generation"] if best else -1,
                      numba.get_num_threads())


_progress_queue = None


def _init_worker(progress_queue) -> None:
    global _progress_queue
    os.environ["NUMBA_NUM_THREADS"] = "1"  # before any roadevo module imports numba in this process
    _progress_queue = progress_queue


@dataclass(frozen=True)
class PlannedRun:
    index: int
    seed: int
    out: Path
    config: dict | None
    """Config of a new run, as a plain dict; None: continue the run in ``out`` with its saved config."""


def _evolve(run: PlannedRun, generations: int | None, report) -> RunSummary:
    from roadevo.config import config_from_dict
    from roadevo.evolution.run import evolve

    cfg = None if run.config is None else config_from_dict(run.config, f"run {run.index}")
    state = evolve(cfg, run.out, resume=cfg is None, generations=generations,
                   on_generation=lambda rec, total: report(run.index, rec["generation"] + 1, total, rec["best_fitness"]))
    return _summary(run.seed, run.out, state.records)


def _run_worker(run: PlannedRun, generations: int | None) -> RunSummary:
    return _evolve(run, generations, lambda *message: _progress_queue.put(message))


def _run_plan(cfg: ExperimentConfig, out_root: Path, n_runs: int, resume: bool) -> list[PlannedRun]:
    """The runs of the set; refuses, before anything starts, to overwrite a run that exists
    when not resuming."""
    from roadevo.config import config_from_dict, config_to_dict
    from roadevo.errors import ConfigError, RunDirError
    from roadevo.evolution.run import CHECKPOINT_FILE, CONFIG_FILE

    if n_runs < 1:
        raise ConfigError(f"--runs must be >= 1, got {n_runs}")
    plan = []
    for i in range(n_runs):
        data = {**config_to_dict(cfg), "seed": cfg.seed + i}
        config_from_dict(data, f"run {i} (seed {cfg.seed + i})")  # a seed past the range fails here, named
        out = out_root / f"seed-{cfg.seed + i}"
        if not resume and (out / CHECKPOINT_FILE).exists():
            raise RunDirError(f"{out}: already holds a run; use --resume to continue the runs or choose another --out")
        # with resume, a started run continues with its saved config; one never started starts now
        plan.append(PlannedRun(i, cfg.seed + i, out, None if resume and (out / CONFIG_FILE).exists() else data))
    if resume and all(run.config is not None for run in plan):
        # resuming a set none of whose runs exists is a wrong seed or directory, not a new set
        found = sorted(p.name for p in out_root.glob("seed-*")) if out_root.is_dir() else []
        raise RunDirError(f"{out_root}: no run of seeds {cfg.seed}..{cfg.seed + n_runs - 1} to resume "
                          f"(found: {', '.join(found) or 'none'})")
    return plan


def evolve_many(cfg: ExperimentConfig, out_root: str | Path, n_runs: int, resume: bool = False, quiet: bool = False,
                workers: int = WORKERS, generations: int | None = None) -> list[RunSummary]:
    """Evolve ``n_runs`` runs with seeds ``cfg.seed + i`` into ``out_root/seed-S``, in ``workers``
    spawned processes (in this process when there is one run or one worker); one progress line.

    With ``resume``, each run already started continues with its own saved config (as
    ``evolve(None, ..., resume=True)``), extended to ``generations`` if given, and a run of the
    set not started yet starts from ``cfg``.
    """
    from tqdm import tqdm

    out_root = Path(out_root)
    plan = _run_plan(cfg, out_root, n_runs, resume)
    # a resumed run's length is only known when it reports; until then assume the config's
    totals = [generations or cfg.generations] * n_runs
    done = [0] * n_runs
    best = [float("-inf")] * n_runs
    bar = None if quiet else tqdm(total=sum(totals), unit="gen", desc=f"{n_runs} runs", dynamic_ncols=True)

    def advance(index, generations_done, total, best_fitness):
        done[index], totals[index] = generations_done, total
        best[index] = max(best[index], best_fitness)
        if bar is not None:
            bar.total, bar.n = sum(totals), sum(done)
            bar.set_postfix(best=f"{max(best):.1f}", refresh=False)
            bar.refresh()

    try:
        if n_runs == 1 or workers <= 1:
            summaries = [_evolve(run, generations, advance) for run in plan]
        else:
            summaries = _evolve_in_workers(plan, min(workers, n_runs), generations, advance)
    finally:
        if bar is not None:
            bar.close()
    if not quiet:
        for s in summaries:
            print(f"{s.out}: {s.generations} generations; last best {s.last_best_fitness:.2f}, "
                  f"best ever {s.best_fitness:.2f} (generation {s.best_generation})")
    return summaries


def _evolve_in_workers(plan, workers: int, generations: int | None, advance) -> list[RunSummary]:
    # fork would copy this process's Numba as it is: its thread count already fixed, its
    # thread pool (if started) unsafe to fork
    ctx = multiprocessing.get_context("spawn")
    progress = ctx.Queue()

    def drain(timeout):
        try:
            while True:
                advance(*progress.get(timeout=timeout))
                timeout = 0
        except queue_module.Empty:
            pass

    with ctx.Pool(workers, initializer=_init_worker, initargs=(progress,)) as pool:
        pending = [pool.apply_async(_run_worker, (run, generations)) for run in plan]
        while not all(p.ready() for p in pending):
            drain(0.5)
            for p in pending:
                if p.ready() and not p.successful():
                    p.get()  # re-raises the worker's error now; leaving the pool stops the other runs
        drain(0)
        return [p.get() for p in pending]
