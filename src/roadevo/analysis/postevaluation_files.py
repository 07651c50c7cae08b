"""The files of the post-evaluation tests: ``roadevo test1`` and ``roadevo test2`` write what
:mod:`roadevo.evaluation.postevaluation` computes (the trial rows, Table 2, Figures 4 and 6)
and, last, ``postevaluation.json`` saying what made them."""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

from roadevo import __version__
from roadevo.analysis import figures, tables
from roadevo.errors import OutputError
from roadevo.evaluation.agents import Agent
from roadevo.provenance import machine_record
from roadevo.evaluation.postevaluation import (DEFAULT_SUITE_SEED, TEST1_COLUMNS, TEST2_COLUMNS, TEST2_ROADS, TEST2_SENSOR_PRESET,
                                               check_suite_seed, check_unique_labels, evaluate_agents, parse_agent_spec,
                                               select_test1_agents, suite_tile_angles, test1_suite, test2_suite, trial_rows)
from roadevo.scene.texture import scene_high_low

TEST1_CSV, TABLE2_MD, TABLE2_CSV, FIGURE4_PNG, FIGURE4_CSV = "test1.csv", "table2.md", "table2.csv", "figure4.png", "figure4.csv"
"""What ``roadevo test1`` writes into its directory, besides :data:`POSTEVALUATION_JSON`."""
TEST2_CSV, FIGURE6_PNG, FIGURE6_CSV = "test2.csv", "figure6.png", "figure6.csv"
"""What ``roadevo test2`` writes into its directory, besides :data:`POSTEVALUATION_JSON`."""
POSTEVALUATION_JSON = "postevaluation.json"
"""Written last by each test: what made its results; its presence means the test is complete."""


def write_settings(out: Path, test: str, agents: list[Agent], n_trials: int, sensor_preset: str | None, seconds: float,
                   **extra) -> Path:
    """``postevaluation.json`` beside a test's results: what made them (version, agents, trials,
    sensor preset: a name, or null for each run's own; the ``extra`` settings likewise), the
    wall-clock ``seconds`` the test took (on a shared machine: its cost there, not a speed) and
    the ``machine`` that ran it (:func:`roadevo.provenance.machine_record`)."""
    info = {"test": test, "roadevo_version": __version__, "trials_per_agent": n_trials, "sensor_preset": sensor_preset,
            "seconds": round(seconds, 2),
            "agents": [{"label": a.label, "run": str(a.run_dir) if a.run_dir is not None else None, "generation": a.generation} for a in agents],
            **extra, "machine": machine_record()}
    path = out / POSTEVALUATION_JSON
    path.write_text(json.dumps(info, indent=1) + "\n")
    return path


def _prepare_out(out: Path) -> Path:
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputError(f"{out}: cannot create the output directory ({e.strerror})") from None
    return out


@dataclass(frozen=True)
class Test1Files:
    trials_csv: Path
    table2_md: Path
    table2_csv: Path
    figure4_png: Path
    figure4_csv: Path


def test1_agents(spec: str | Path, top: int) -> list[Agent]:
    """The agents Test I takes from ``spec``: a run directory's ``top`` (the paper's selection),
    or the one agent of ``RUN_DIR:GEN`` or of a genome file (:func:`parse_agent_spec`)."""
    return select_test1_agents(spec, top) if Path(spec).is_dir() else [parse_agent_spec(str(spec))]


def run_test1(run_dirs: list[str | Path], top: int = 100, out: str | Path = "test1", sensor_preset: str | None = None,
              quiet: bool = False, tile_angles: str | None = None, scene_contrast: float | None = None,
              suite_seed: int = DEFAULT_SUITE_SEED) -> Test1Files:
    """Test I of the ``top`` agents of each run (or of single agents, :func:`test1_agents`): test1.csv,
    Table 2 (Markdown + CSV), Figure 4 (PNG + CSV).
    ``tile_angles``: the reading of the random roads' angles (None: the one the runs share);
    ``scene_contrast``: H − L of the colour scenes for every agent (None: each run's own);
    ``suite_seed``: the seed of the suite's random roads and noise (another than the default
    gives a fresh suite of the same design: agents chosen on one suite, scored on trials they
    were not chosen on)."""
    check_suite_seed(suite_seed)
    if scene_contrast is not None:
        scene_high_low(scene_contrast)  # out of range: a TextureError before any work
    started = time.perf_counter()
    agents = [a for d in run_dirs for a in test1_agents(d, top)]
    check_unique_labels(agents)
    out = _prepare_out(out)
    tile_angles = suite_tile_angles(agents) if tile_angles is None else tile_angles
    trials = test1_suite(seed=suite_seed, tile_angles=tile_angles)
    outcomes = evaluate_agents(agents, trials, sensor_preset, progress=None if quiet else "Test I", scene_contrast=scene_contrast)
    rows = trial_rows(agents, trials, outcomes)
    files = write_test1_tables(rows, out)
    tables.write_dicts(files.trials_csv, rows, TEST1_COLUMNS)
    write_settings(out, "I", agents, len(trials), sensor_preset, seconds=time.perf_counter() - started, top=top,
                   tile_angles=tile_angles, scene_contrast=scene_contrast, suite_seed=suite_seed)
    return files


def write_test1_tables(rows: list[dict], out: Path) -> Test1Files:
    """Table 2 (Markdown + CSV) and Figure 4 (PNG + CSV, the best agent of each run) of Test I
    trial ``rows`` into ``out``, e.g. of several runs tested one by one, their rows put together."""
    files = Test1Files(out / TEST1_CSV, out / TABLE2_MD, out / TABLE2_CSV, out / FIGURE4_PNG, out / FIGURE4_CSV)
    summaries = tables.summarise_agents(rows)
    tables.write_table2(summaries[: tables.TABLE2_ROWS], files.table2_md, files.table2_csv)
    best = tables.best_per_run(summaries)
    fig4 = tables.figure4_data(rows, [s.agent for s in best])
    tables.write_dicts(files.figure4_csv, fig4)
    figures.figure4(fig4, files.figure4_png)
    return files


@dataclass(frozen=True)
class Test2Files:
    trials_csv: Path
    figure6_png: Path
    figure6_csv: Path


def run_test2(agent_specs: list[str], n_roads: int = TEST2_ROADS, out: str | Path = "test2",
              sensor_preset: str | None = TEST2_SENSOR_PRESET, quiet: bool = False,
              suite_seed: int = DEFAULT_SUITE_SEED) -> Test2Files:
    """Test II of each agent: test2.csv and Figure 6 (PNG + CSV). ``sensor_preset``: None for
    each run's own; by default :data:`TEST2_SENSOR_PRESET`. ``suite_seed``: as :func:`run_test1`'s."""
    check_suite_seed(suite_seed)
    started = time.perf_counter()
    agents = [parse_agent_spec(s) for s in agent_specs]
    check_unique_labels(agents)
    tile_angles = suite_tile_angles(agents)
    trials = test2_suite(n_roads, seed=suite_seed, tile_angles=tile_angles)
    out = _prepare_out(out)
    outcomes = evaluate_agents(agents, trials, sensor_preset, progress=None if quiet else "Test II")
    rows = trial_rows(agents, trials, outcomes)
    files = Test2Files(out / TEST2_CSV, out / FIGURE6_PNG, out / FIGURE6_CSV)
    tables.write_dicts(files.trials_csv, rows, TEST2_COLUMNS)
    fig6 = tables.figure6_data(rows)
    tables.write_dicts(files.figure6_csv, fig6)
    figures.figure6(fig6, files.figure6_png)
    write_settings(out, "II", agents, len(trials), sensor_preset, seconds=time.perf_counter() - started, roads_per_pair=n_roads,
                   tile_angles=tile_angles, suite_seed=suite_seed)
    return files
