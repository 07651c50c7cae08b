"""Executing many evolutionary runs: local worker processes or a Ray cluster, one progress bar.

Every way of running several runs goes through :func:`execute_runs`: ``roadevo evolve --runs
K`` (seeds SEED, SEED+1, … in OUT/seed-S) and ``roadevo campaign`` (variants × seeds, see
:mod:`roadevo.campaigns.campaign`). A run is a :class:`PlannedRun`: a directory and the
config it must hold. The task that executes it decides when it starts whether to begin the run
or resume it (a ``config.toml`` is there), so the same task can be repeated after any kill, by
a rerun or by Ray's retry, and continues from the run's last checkpoint; as a run's result does
not depend on where or in how many pieces it was computed (every draw is seeded by (seed,
stream, generation), and results do not depend on the number of Numba threads, see
:mod:`roadevo.trial.engine`), the final files are those of one uninterrupted run.

This module imports nothing that loads Numba at import time: a local worker unpickles its task
functions from here, and must set ``NUMBA_NUM_THREADS`` before Numba reads it. For the same
reason configs travel to workers as plain dicts.
"""

from __future__ import annotations

import multiprocessing
import multiprocessing.connection
import os
import queue as queue_module
import sys
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Callable

from roadevo.errors import CampaignError, ConfigError, OptionalDependencyError, RoadevoError, RunDirError

if TYPE_CHECKING:
    from roadevo.config import ExperimentConfig

RAY_INSTALL = 'pip install "ray>=2.9"  (or: pip install "roadevo[ray]")'
"""How to get Ray, for the messages of a missing install."""


@dataclass(frozen=True)
class Backend:
    """Where and how wide the runs execute."""

    workers: int = 0
    """Local worker processes, each evolving one run at a time (0: one per run, up to one per core)."""
    threads: int = 0
    """Numba threads per run (0: the cores left to each worker, at least 1; on Ray the cluster's
    CPUs shared among the runs)."""
    ray_address: str | None = None
    """None: local worker processes. Otherwise run on Ray: '' for ``ray.init()`` (a local Ray,
    or the cluster named by RAY_ADDRESS), 'auto' for the cluster of ``ray start --head`` on
    this machine, or a 'HOST:PORT' / 'ray://HOST:PORT' address."""
    ray_retries: int = 3
    """Times Ray reruns a run whose worker or node died (each retry resumes from the run's checkpoint)."""


def local_layout(backend: Backend, n_runs: int, cpus: int | None = None) -> tuple[int, int]:
    """(worker processes, Numba threads per worker) for ``n_runs`` runs on this machine: by default
    one worker per run up to one per core, and the cores left shared among the workers. Several
    single-threaded runs use cores better than one wide run: the serial parts of a generation
    (roads, bookkeeping, breeding) of one run overlap the parallel parts of another."""
    cpus = cpus or os.cpu_count() or 1
    workers = backend.workers or max(1, min(n_runs, cpus))
    workers = min(workers, n_runs)
    threads = backend.threads or max(1, cpus // workers)
    return workers, threads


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


@dataclass(frozen=True)
class PlannedRun:
    index: int
    label: str
    """How progress and errors name the run: 'seed-S' or 'VARIANT/seed-S'."""
    seed: int
    out: Path
    config: dict | None
    """The run's config as a plain dict; None: continue the run in ``out`` with its saved config."""
    post: dict | None = None
    """The campaign's post-steps (:class:`roadevo.campaigns.post_steps.PostSteps` as a dict), run
    after the evolution by the same task; None: none."""


def execute_run(run: PlannedRun, generations: int | None, report: Callable) -> RunSummary:
    """Evolve one planned run to its end (new, or resumed when its directory holds one), then its
    post-steps. ``report(kind, index, *values)``: 'start'; 'gen' with generations done, total and
    best fitness; 'post' when the evolution is over and the post-steps begin; 'done'. Safe to
    repeat after a kill at any point."""
    from roadevo.config import config_from_dict
    from roadevo.evolution.run import evolve
    from roadevo.evolution.rundir import CONFIG_FILE, GENERATIONS_FILE, read_generations, run_lock

    cfg = None if run.config is None else config_from_dict(run.config, f"{run.out}")
    resume = cfg is None or (run.out / CONFIG_FILE).exists()
    # held from the first look at the directory to the last post-step: a second campaign on
    # the same directory is refused for this run instead of writing it too
    with run_lock(run.out, create=cfg is not None):
        if generations is None and resume and cfg is not None:
            generations = cfg.generations  # a planned run longer than the one on disk extends it
        before = len(read_generations(run.out)) if resume and (run.out / GENERATIONS_FILE).exists() else 0
        if generations is not None and 0 < before < generations:
            keep_stale_post_steps(run.out, before)
        report("start", run.index)
        state = evolve(cfg, run.out, resume=resume, generations=generations,
                       on_generation=lambda rec, total: report("gen", run.index, rec["generation"] + 1, total, rec["best_fitness"]))
        if run.post is not None:
            from roadevo.campaigns.post_steps import PostSteps, run_post_steps

            report("post", run.index)
            run_post_steps(run.out, PostSteps(**run.post))
    report("done", run.index)
    return _summary(run.seed, run.out, state.records)


def keep_stale_post_steps(run_dir: Path, generations: int) -> None:
    """Move the post-steps of a run about to be extended beyond ``generations`` aside, as
    ``test1.gen-N/`` and so on: they describe the shorter run, and the extended one gets its own."""
    from roadevo.campaigns.post_steps import TEST1_DIR, TEST2_DIR

    for name in (TEST1_DIR, TEST2_DIR):
        stale, kept = run_dir / name, run_dir / f"{name}.gen-{generations}"
        if stale.exists():
            if kept.exists():
                raise RunDirError(f"{stale}: the run is being extended beyond {generations} generations and its "
                                  f"post-steps must move aside, but {kept} exists already")
            stale.rename(kept)


_progress_queue = None


WORKER_ORPHANED_EXIT = 3
"""The exit status of a local worker that ended because its driver had died."""


def _end_with_the_driver() -> None:
    # A driver killed before its pool's `with` block closes (SIGKILL, or SIGTERM to a library
    # caller's script, where roadevo sets no handler) left its workers running, writing their
    # runs with nobody to take their results. The driver's end closes the pipe behind this
    # process's parent sentinel; ending at once is as safe as any kill (checkpoints are atomic).
    multiprocessing.connection.wait([multiprocessing.parent_process().sentinel])
    os._exit(WORKER_ORPHANED_EXIT)


def _init_worker(progress_queue, threads: int) -> None:
    global _progress_queue
    os.environ["NUMBA_NUM_THREADS"] = str(threads)  # before any roadevo module imports numba in this process
    os.environ["OPENBLAS_NUM_THREADS"] = os.environ["OMP_NUM_THREADS"] = str(threads)  # and NumPy's BLAS (CMA-ES)
    _progress_queue = progress_queue
    threading.Thread(target=_end_with_the_driver, name="roadevo-driver-watch", daemon=True).start()


def _run_worker(run: PlannedRun, generations: int | None) -> RunSummary:
    return execute_run(run, generations, lambda *message: _progress_queue.put(message))


def _ray_task(run: PlannedRun, generations: int | None, threads: int, progress) -> RunSummary:
    """One run as a Ray task: it writes the run directory itself (shared storage), reserves
    ``threads`` CPUs (num_cpus) and uses as many Numba threads."""
    import numba

    numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    return execute_run(run, generations, lambda *message: progress.put_nowait(message))


def _saved_generations(out: Path) -> int:
    """The length of the run saved in ``out`` (for the progress bar, before it reports)."""
    import tomllib

    from roadevo.evolution.rundir import CONFIG_FILE

    try:
        return int(tomllib.loads((out / CONFIG_FILE).read_text()).get("generations", 0))
    except (OSError, ValueError, tomllib.TOMLDecodeError):
        return 0  # the run's own resume names the problem


STATE_OF_EVENT = {"start": "running", "post": "post-steps", "done": "done"}
"""What a run's report of each kind makes it, on the progress bar."""


class Progress:
    """One bar for a set of runs: generations done over all runs, and runs done / running / in
    post-steps / left."""

    def __init__(self, plan: list[PlannedRun], totals: list[int], done: list[int], quiet: bool, desc: str):
        from tqdm import tqdm

        self.plan, self.totals, self.done = plan, totals, done
        self.state = ["done" if d >= t else "left" for d, t in zip(done, totals)]
        self.best = float("-inf")
        self.bar = None if quiet else tqdm(total=sum(totals), initial=sum(done), unit="gen", desc=desc, dynamic_ncols=True)
        self.refresh()

    def event(self, kind: str, index: int, *values) -> None:
        if kind in STATE_OF_EVENT:
            self.state[index] = STATE_OF_EVENT[kind]
        elif kind == "gen":
            generations_done, total, best = values
            self.done[index], self.totals[index] = generations_done, total
            self.best = max(self.best, best)
        self.refresh()

    def finished(self, index: int, summary: RunSummary | None) -> None:
        self.state[index] = "done" if summary is not None else "failed"
        if summary is not None:
            self.done[index] = self.totals[index] = summary.generations
        self.refresh()

    def failed(self, index: int, error: RoadevoError) -> None:
        """Say at once, even with ``quiet``, which run failed and why: a campaign goes on for
        hours after it, and only names every failure again when all its runs have ended."""
        run = self.plan[index]
        message = f"{run.label} ({run.out}) failed; the other runs go on: {error}"
        if self.bar is not None:
            self.bar.write(message, file=sys.stderr)
        else:
            print(message, file=sys.stderr, flush=True)
        self.finished(index, None)

    def refresh(self) -> None:
        if self.bar is None:
            return
        counts = {k: self.state.count(k) for k in ("done", "running", "post-steps", "left", "failed")}
        post = f"runs {counts['done']} done, {counts['running']} running, {counts['left']} left"
        if counts["post-steps"]:
            post += f", {counts['post-steps']} in post-steps"
        if counts["failed"]:
            post += f", {counts['failed']} failed"
        if self.best > float("-inf"):
            post += f"; best {self.best:.1f}"
        self.bar.total, self.bar.n = sum(self.totals), sum(self.done)
        self.bar.set_postfix_str(post, refresh=False)
        self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def execute_runs(plan: list[PlannedRun], backend: Backend = Backend(), generations: int | None = None,
                 quiet: bool = False, desc: str = "runs", skip: set[int] = frozenset(),
                 progress_done: list[int] | None = None) -> dict[int, RunSummary]:
    """Execute every planned run not in ``skip`` (runs known finished) on ``backend``, one
    progress bar over all of them. Returns the summaries by run index.

    A run failing with a roadevo error (a damaged run directory, say) does not stop the others:
    when all have ended, a CampaignError names every failed run and its problem. Any other
    exception is a bug and stops everything at once.
    """
    totals = [generations or (run.config["generations"] if run.config is not None else _saved_generations(run.out)) for run in plan]
    done = list(progress_done) if progress_done is not None else [0] * len(plan)
    for i in skip:
        totals[i] = max(totals[i], done[i])
        done[i] = totals[i]
    progress = Progress(plan, totals, done, quiet, desc)
    todo = [run for run in plan if run.index not in skip]
    failures: dict[int, RoadevoError] = {}
    summaries: dict[int, RunSummary] = {}

    def finished(index, summary=None, error=None):
        if error is not None:
            failures[index] = error
            progress.failed(index, error)
        else:
            summaries[index] = summary
            progress.finished(index, summary)

    try:
        if not todo:
            pass
        elif backend.ray_address is not None:
            _execute_on_ray(todo, backend, generations, progress, finished)
        else:
            workers, threads = local_layout(backend, len(todo))
            if workers == 1:
                _execute_here(todo, threads, generations, progress, finished)
            else:
                _execute_in_workers(todo, workers, threads, generations, progress, finished)
    finally:
        progress.close()
    if failures:
        lines = [f"{plan[i].label} ({plan[i].out}): {e}" for i, e in sorted(failures.items())]
        raise CampaignError(f"{len(failures)} of {len(plan)} runs failed (the others are complete):\n  " + "\n  ".join(lines))
    return summaries


def _execute_here(todo, threads: int, generations, progress: Progress, finished) -> None:
    import numba

    numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    for run in todo:
        try:
            finished(run.index, execute_run(run, generations, progress.event))
        except RoadevoError as e:
            finished(run.index, error=e)


def _execute_in_workers(todo, workers: int, threads: int, generations, progress: Progress, finished) -> None:
    # fork would copy this process's Numba as it is: its thread count already fixed, its
    # thread pool (if started) unsafe to fork
    ctx = multiprocessing.get_context("spawn")
    events = ctx.Queue()

    def drain(timeout):
        try:
            while True:
                progress.event(*events.get(timeout=timeout))
                timeout = 0
        except queue_module.Empty:
            pass

    with ctx.Pool(workers, initializer=_init_worker, initargs=(events, threads)) as pool:
        pending = {run.index: pool.apply_async(_run_worker, (run, generations)) for run in todo}
        while pending:
            drain(0.5)
            for index, p in list(pending.items()):
                if not p.ready():
                    continue
                del pending[index]
                drain(0)
                try:
                    finished(index, p.get())
                except RoadevoError as e:
                    finished(index, error=e)
                # anything else re-raises here; leaving the pool stops the other runs


def _init_ray(address: str):
    try:
        import ray
    except ImportError:
        raise OptionalDependencyError(f"--ray needs Ray: {RAY_INSTALL}") from None
    if not ray.is_initialized():
        ray.init(address=address or None, include_dashboard=False)  # the tasks' stderr (a checkpoint fallback) reaches the user
    return ray


def ray_threads(backend: Backend, n_runs: int, cluster_cpus: float) -> int:
    """Numba threads (= CPUs reserved) per run on Ray: the given count, or the cluster's CPUs
    shared among the runs, at least 1."""
    return backend.threads or max(1, int(cluster_cpus) // max(1, n_runs))


def _execute_on_ray(todo, backend: Backend, generations, progress: Progress, finished) -> None:
    ray = _init_ray(backend.ray_address)
    from ray.util.queue import Queue

    threads = ray_threads(backend, len(todo), ray.cluster_resources().get("CPU", 1))
    events = Queue()
    task = ray.remote(_ray_task).options(num_cpus=threads, max_retries=backend.ray_retries, retry_exceptions=False)
    pending = {task.remote(run, generations, threads, events): run.index for run in todo}

    def drain():
        while not events.empty():
            progress.event(*events.get_nowait())

    try:
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1, timeout=0.5)
            drain()
            for ref in ready:
                index = pending.pop(ref)
                try:
                    finished(index, ray.get(ref))
                except ray.exceptions.RayTaskError as e:
                    if isinstance(e.cause, RoadevoError):
                        finished(index, error=e.cause)
                    else:
                        raise
                except (ray.exceptions.WorkerCrashedError, ray.exceptions.NodeDiedError, ray.exceptions.OutOfMemoryError) as e:
                    # retries spent: the run keeps its checkpoint, and a rerun resumes it
                    finished(index, error=CampaignError(
                        f"its Ray worker died {backend.ray_retries + 1} times ({type(e).__name__}); rerun the command "
                        "to resume it from its checkpoint"))
        drain()
    finally:
        for ref in pending:
            ray.cancel(ref, force=True)
        ray.kill(events.actor)


# --- roadevo evolve --runs K ----------------------------------------------------------------------


def _run_plan(cfg: ExperimentConfig, out_root: Path, n_runs: int, resume: bool) -> list[PlannedRun]:
    """The runs of the set; refuses, before anything starts, to overwrite a run that exists
    when not resuming."""
    from roadevo.config import config_from_dict, config_to_dict
    from roadevo.evolution.rundir import CONFIG_FILE, RUN_DIR_PREFIX, has_checkpoint, run_dir_name

    if n_runs < 1:
        raise ConfigError(f"--runs must be >= 1, got {n_runs}")
    plan = []
    for i in range(n_runs):
        data = {**config_to_dict(cfg), "seed": cfg.seed + i}
        config_from_dict(data, f"run {i} (seed {cfg.seed + i})")  # a seed past the range fails here, named
        out = out_root / run_dir_name(cfg.seed + i)
        if not resume and has_checkpoint(out):
            raise RunDirError(f"{out}: already holds a run; use --resume to continue the runs or choose another --out")
        # with resume, a started run continues with its saved config; one never started starts now
        plan.append(PlannedRun(i, out.name, cfg.seed + i, out, None if resume and (out / CONFIG_FILE).exists() else data))
    if resume and all(run.config is not None for run in plan):
        # resuming a set none of whose runs exists is a wrong seed or directory, not a new set
        found = sorted(p.name for p in out_root.glob(f"{RUN_DIR_PREFIX}*")) if out_root.is_dir() else []
        raise RunDirError(f"{out_root}: no run of seeds {cfg.seed}..{cfg.seed + n_runs - 1} to resume "
                          f"(found: {', '.join(found) or 'none'})")
    return plan


def evolve_many(cfg: ExperimentConfig, out_root: str | Path, n_runs: int, resume: bool = False, quiet: bool = False,
                backend: Backend = Backend(), generations: int | None = None) -> list[RunSummary]:
    """Evolve ``n_runs`` runs with seeds ``cfg.seed + i`` into ``out_root/seed-S`` on ``backend``
    (a one-variant campaign without post-steps); one progress bar.

    With ``resume``, each run already started continues with its own saved config (as
    ``evolve(None, ..., resume=True)``), extended to ``generations`` if given, and a run of the
    set not started yet starts from ``cfg``.
    """
    out_root = Path(out_root)
    plan = _run_plan(cfg, out_root, n_runs, resume)
    summaries = execute_runs(plan, backend, generations or None, quiet, desc=f"{n_runs} runs")
    ordered = [summaries[run.index] for run in plan]
    if not quiet:
        for s in ordered:
            print(f"{s.out}: {s.generations} generations; last best {s.last_best_fitness:.2f}, "
                  f"best ever {s.best_fitness:.2f} (generation {s.best_generation})")
    return ordered
