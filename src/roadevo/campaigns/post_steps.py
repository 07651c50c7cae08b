"""The post-steps of a campaign's runs: what is done with each run after its evolution, in its
run directory (Test I into ``RUN/test1/``, Test II into ``RUN/test2/``), by the task that
evolved it. A step is complete once its ``postevaluation.json`` is there (written last), so a
repeated task skips it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from roadevo.analysis import tables
from roadevo.analysis.postevaluation_files import POSTEVALUATION_JSON, TEST1_CSV, run_test1, run_test2

TEST1_DIR, TEST2_DIR = "test1", "test2"
"""Post-step outputs, inside each run directory."""


@dataclass(frozen=True)
class PostSteps:
    """The ``[post]`` table: what is done with each run after its evolution, in its run directory."""

    test1_top: int = 0
    """Test I of the fittest individual of each of the run's top K generations (by best fitness)
    into ``RUN/test1/`` (0: no Test I; the paper: 100). Needed to decide which runs solve all three scenes."""
    test2_roads: int = 0
    """Test II of the run's best agent (its best Test I agent; without Test I its fittest
    generation's best) on this many roads per texture pair into ``RUN/test2/`` (0: no Test II; the paper: 75)."""
    test2_sensor_preset: str = "precise"
    """Fast-sensor preset of Test II: 'precise' (Test II's default), 'standard', 'fast' or 'run' (each run's own)."""


def post_done(run: Path, post: PostSteps) -> bool:
    return ((post.test1_top == 0 or (run / TEST1_DIR / POSTEVALUATION_JSON).exists())
            and (post.test2_roads == 0 or (run / TEST2_DIR / POSTEVALUATION_JSON).exists()))


def run_post_steps(run: Path, post: PostSteps) -> None:
    """The post-steps of one finished run, each skipped when complete already (its
    postevaluation.json is written last)."""
    if post.test1_top and not (run / TEST1_DIR / POSTEVALUATION_JSON).exists():
        run_test1([run], post.test1_top, run / TEST1_DIR, quiet=True)
    if post.test2_roads and not (run / TEST2_DIR / POSTEVALUATION_JSON).exists():
        best = run_test1_best(run)
        agent = f"{run}:{best.generation}" if best is not None else str(run)
        preset = None if post.test2_sensor_preset == "run" else post.test2_sensor_preset
        run_test2([agent], post.test2_roads, run / TEST2_DIR, preset, quiet=True)


def run_test1_best(run: Path):
    """The run's best Test I agent (Table 2 order) as an AgentSummary, or None without Test I."""
    path = run / TEST1_DIR / TEST1_CSV
    if not (run / TEST1_DIR / POSTEVALUATION_JSON).exists():
        return None
    best = tables.best_agent(tables.read_trials_csv(path))
    return best[0] if best else None
