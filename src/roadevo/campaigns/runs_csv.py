"""The table of runs, ``runs.csv``: one row per run, with its outcome in evolution and its best
Test I agent per colour scene.

`roadevo campaign` writes one for each campaign directory, and experiments/summarise_test1.py one
for the runs it is given (with a few columns more); the experiment scripts that compare
campaigns read them back with :func:`read_runs_csv`. A row names its run folder relative to
the table's own folder, so that a results tree read from another place or machine still finds
its runs.
"""

from __future__ import annotations

import csv
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from roadevo.analysis import tables
from roadevo.analysis.postevaluation_files import POSTEVALUATION_JSON, TEST1_CSV
from roadevo.campaigns.post_steps import TEST1_DIR
from roadevo.errors import RunsCsvError
from roadevo.evaluation.outcomes import run_outcome as records_outcome
from roadevo.evaluation.outcomes import solves_all_scenes
from roadevo.evaluation.postevaluation import TEST1_SCENES
from roadevo.evolution.rundir import read_generations
from roadevo.trial.fitness import ESCAPE_WINDOW

RUNS_CSV = "runs.csv"

SCENE_COLUMNS = tuple(f"test1_scene{s}_pct" for s in TEST1_SCENES)
REQUIRED_COLUMNS = ("variant", "seed", "test1_agent", "test1_success_pct", "solves_all_scenes")
"""What every reader needs: which run it is, and its Test I verdict. The other columns of a
table that :func:`runs_csv_row` writes are read where the table has them."""


# --- writing ------------------------------------------------------------------------------------------


def run_dir_column(run: str | Path, *, table_dir: str | Path) -> str:
    """A run's folder as a runs.csv in ``table_dir`` records it (its ``run_dir`` column):
    relative to that folder."""
    return Path(os.path.relpath(Path(run).absolute(), Path(table_dir).absolute())).as_posix()


def runs_csv_row(variant: str, seed: int, run: Path, test1_rows: list[dict] | None = None, *,
                   table_dir: str | Path) -> dict:
    """One row of runs.csv, the table to be written in ``table_dir``; the run's best Test I agent
    is taken from ``test1_rows`` (its rows of a Test I trials file) or, when None, from the run's
    own ``test1/`` post-step. A run without a Test I has its Test I columns empty."""
    rows = read_generations(run)
    best = max(rows, key=lambda r: r["best_fitness"])
    outcome = records_outcome(rows)
    row = {"variant": variant, "seed": seed, "run_dir": run_dir_column(run, table_dir=table_dir), "generations": len(rows),
           "best_fitness": best["best_fitness"], "best_generation": best["generation"],
           f"best_fitness_last{ESCAPE_WINDOW}": outcome.final_best, f"mean_fitness_last{ESCAPE_WINDOW}": outcome.final_mean,
           "escaped": int(outcome.escaped),
           "escape_generation": "" if outcome.escape_generation is None else outcome.escape_generation,
           "follower": int(outcome.follower),
           "test1_agent": "", "test1_trials": "", "test1_successes": "", "test1_success_pct": ""}
    row.update({column: "" for column in SCENE_COLUMNS})
    row["solves_all_scenes"] = ""
    if test1_rows is None and (run / TEST1_DIR / POSTEVALUATION_JSON).exists():
        test1_rows = tables.read_trials_csv(run / TEST1_DIR / TEST1_CSV)
    test1_best = tables.best_agent(test1_rows) if test1_rows else None
    if test1_best is not None:
        top, by_scene = test1_best
        row.update({"test1_agent": top.agent, "test1_trials": top.trials, "test1_successes": top.successes,
                    "test1_success_pct": top.success_pct})
        by_scene = {s: by_scene.get(s, 0.0) for s in TEST1_SCENES}
        row.update({f"test1_scene{s}_pct": v for s, v in by_scene.items()})
        row["solves_all_scenes"] = int(solves_all_scenes(by_scene))
    return row


# --- reading ------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RunsCsvRow:
    """One run as a runs.csv row records it. Test I fields are None for a run without a Test I
    (its ``test1_agent`` is empty); outcome fields are None where the table lacks their column."""

    table: Path
    """The runs.csv it was read from."""
    line: int
    """Its line in that file (the header is line 1)."""
    variant: str
    """The campaign's variant, or summarise_test1.py's reading or group."""
    seed: int
    run_dir: Path | None
    """The run's folder as a path from here (the table records it from its own folder)."""
    escaped: bool | None
    """The population mean left the blind-driver level and stayed above it."""
    follower: bool | None
    """The best fitness over the last generations is that of a road follower."""
    test1_agent: str | None
    """The run's best Test I agent, ``SEED-GENERATION``."""
    test1_success_pct: float | None
    test1_scene_pct: Mapping[int, float] | None
    """Its success % in each colour scene (None where the table lacks the scene columns)."""
    solves_all_scenes: bool | None
    """Its success is at least ``outcomes.SOLVED_PCT`` % in every scene."""
    columns: Mapping[str, str] = field(repr=False)
    """Every column of the row, as written, for those a reader adds (``test2_success_pct``)."""

    @property
    def tested(self) -> bool:
        return self.test1_agent is not None

    @property
    def test1_generation(self) -> int | None:
        """The generation of the best Test I agent."""
        return None if self.test1_agent is None else int(self.test1_agent.rsplit("-", 1)[1])

    @property
    def worst_scene_pct(self) -> float | None:
        """The best Test I agent's success in its worst colour scene."""
        return None if self.test1_scene_pct is None else min(self.test1_scene_pct.values())

    @property
    def where(self) -> str:
        """``FILE, line N``, for messages about this row."""
        return f"{self.table}, line {self.line}"


def read_runs_csv(path: str | Path, *, tested_only: bool = False) -> list[RunsCsvRow]:
    """The rows of a runs.csv, in file order (only those with a Test I agent where
    ``tested_only``). Refused, with the file, line and column: a missing file or required column,
    a value that is not what its column holds, and a run (variant and seed) given twice."""
    path = Path(path)
    try:
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            header = reader.fieldnames or []
            missing = [c for c in REQUIRED_COLUMNS if c not in header]
            if missing:
                raise RunsCsvError(f"{path}: no column {', '.join(missing)} (expected the runs.csv of `roadevo campaign` "
                                   f"or experiments/summarise_test1.py; it has {', '.join(header) or 'nothing'})")
            raw_rows = list(reader)
    except FileNotFoundError:
        raise RunsCsvError(f"{path}: no such file (expected the runs.csv of `roadevo campaign` "
                           "or experiments/summarise_test1.py)") from None
    except IsADirectoryError:
        raise RunsCsvError(f"{path}: is a folder (expected a runs.csv file)") from None
    rows, seen = [], {}
    for line, raw in enumerate(raw_rows, start=2):
        row = _typed_row(path, line, raw)
        if (row.variant, row.seed) in seen:
            raise RunsCsvError(f"{row.where}: variant {row.variant} has seed {row.seed} twice (also line "
                               f"{seen[row.variant, row.seed]})")
        seen[row.variant, row.seed] = line
        if row.tested or not tested_only:
            rows.append(row)
    return rows


def _typed_row(path: Path, line: int, raw: dict[str, str]) -> RunsCsvRow:
    def fail(column: str, expected: str) -> RunsCsvError:
        return RunsCsvError(f"{path}, line {line}, column {column}: expected {expected}, got {raw[column]!r}")

    def integer(column: str) -> int:
        try:
            return int(raw[column])
        except (TypeError, ValueError):
            raise fail(column, "an integer") from None

    def flag(column: str) -> bool | None:
        if column not in raw:
            return None
        if raw[column] not in ("0", "1"):
            raise fail(column, "0 or 1")
        return raw[column] == "1"

    def percentage(column: str) -> float:
        try:
            value = float(raw[column])
        except (TypeError, ValueError):
            raise fail(column, "a percentage") from None
        if not 0.0 <= value <= 100.0:
            raise fail(column, "a percentage from 0 to 100")
        return value

    if not raw["variant"]:
        raise fail("variant", "a variant name")
    seed = integer("seed")
    run_dir = Path(os.path.normpath(path.parent / raw["run_dir"])) if raw.get("run_dir") else None
    escaped, follower = flag("escaped"), flag("follower")
    agent = raw["test1_agent"] or None
    pct = scenes = solves = None
    if agent is not None:
        head, sep, generation = agent.rpartition("-")
        if not sep or not head or not generation.isdigit():
            raise fail("test1_agent", "an agent SEED-GENERATION")
        pct = percentage("test1_success_pct")
        if all(c in raw for c in SCENE_COLUMNS):
            scenes = {s: percentage(c) for s, c in zip(TEST1_SCENES, SCENE_COLUMNS)}
        solves = flag("solves_all_scenes")
    else:
        for column in ("test1_success_pct", "solves_all_scenes", *SCENE_COLUMNS):
            if raw.get(column):
                raise fail(column, "nothing, since the row has no test1_agent")
    return RunsCsvRow(table=path, line=line, variant=raw["variant"], seed=seed, run_dir=run_dir, escaped=escaped,
                       follower=follower, test1_agent=agent, test1_success_pct=pct, test1_scene_pct=scenes,
                       solves_all_scenes=solves, columns=dict(raw))
