"""The table of runs (runs.csv): what the writer writes, the reader reads back, typed; bad tables
are refused with the file, the line and the column."""

from pathlib import Path

import pytest

from helpers import write_runs_csv

from roadevo.analysis.tables import write_dicts
from roadevo.campaigns.runs_csv import RUNS_CSV, read_runs_csv, run_dir_column, runs_csv_row
from roadevo.errors import RunsCsvError

RESULTS = Path(__file__).resolve().parents[2] / "docs" / "results"
RUN_204 = RESULTS / "default-4000" / "default-4000" / "seed-204"


def test_a_committed_run_written_and_read_back_is_the_same_run(tmp_path):
    """A committed run with its own Test I, through the writer (as `roadevo campaign` writes
    it) and the reader, from a table in another folder."""
    table = tmp_path / "elsewhere" / RUNS_CSV
    table.parent.mkdir()
    written = runs_csv_row("default-4000", 204, RUN_204, table_dir=table.parent)
    write_dicts(table, [written])
    (row,) = read_runs_csv(table)
    assert (row.variant, row.seed, row.line, row.table) == ("default-4000", 204, 2, table)
    assert row.run_dir.resolve() == RUN_204.resolve()
    # docs/results.md, "The default at 4000 generations": 204-3980 solves all three scenes
    assert row.test1_agent == "204-3980" and row.test1_generation == 3980 and row.tested
    assert row.solves_all_scenes is True and row.escaped is True and row.follower is True
    assert row.test1_success_pct == pytest.approx(written["test1_success_pct"], rel=1e-5)
    assert row.test1_scene_pct == pytest.approx({s: written[f"test1_scene{s}_pct"] for s in (1, 2, 3)}, rel=1e-5)
    assert row.worst_scene_pct == min(row.test1_scene_pct.values()) >= 50.0
    assert row.columns["generations"] == "4000"


def test_the_committed_summary_of_summarise_test1_reads(tmp_path):
    """summarise_test1.py's table (three columns more, full-precision floats) names runs that exist."""
    rows = read_runs_csv(RESULTS / "default-4000" / "summary" / RUNS_CSV)
    assert rows and all(r.run_dir.is_dir() and r.tested for r in rows)
    assert {r.variant for r in rows} <= {"high-contrast", "default-4000"}
    assert all(set(r.columns) >= {"test1_agents", "test1_agents_meeting_rule", "test2_success_pct"} for r in rows)


def test_runs_without_a_test_i_and_absent_columns_read_as_none(tmp_path):
    table = write_runs_csv(tmp_path / RUNS_CSV, [
        {"seed": 1, "test1_agent": "1-7", "test1_success_pct": 40.0, "solves_all_scenes": 0},
        {"seed": 2, "test1_agent": "", "test1_success_pct": "", "solves_all_scenes": ""}])
    tested, untested = read_runs_csv(table)
    assert tested.tested and tested.test1_success_pct == 40.0 and tested.solves_all_scenes is False
    assert tested.escaped is None and tested.follower is None and tested.run_dir is None  # no such columns
    assert tested.test1_scene_pct is None and tested.worst_scene_pct is None
    assert not untested.tested and untested.test1_success_pct is None and untested.test1_generation is None
    assert [r.seed for r in read_runs_csv(table, tested_only=True)] == [1]


def test_run_dir_column_is_relative_to_the_tables_folder(tmp_path):
    run = tmp_path / "campaign" / "v" / "seed-3"
    assert run_dir_column(run, table_dir=tmp_path / "campaign" / "so-far") == "../v/seed-3"


@pytest.mark.parametrize("row, message", [
    ({"seed": "x"}, r"line 2, column seed: expected an integer, got 'x'"),
    ({"seed": 1, "variant": ""}, r"line 2, column variant: expected a variant name, got ''"),
    ({"seed": 1, "escaped": "yes"}, r"line 2, column escaped: expected 0 or 1, got 'yes'"),
    ({"seed": 1, "test1_agent": "best", "test1_success_pct": 5, "solves_all_scenes": 0},
     r"line 2, column test1_agent: expected an agent SEED-GENERATION, got 'best'"),
    ({"seed": 1, "test1_success_pct": 101, "solves_all_scenes": 1},
     r"line 2, column test1_success_pct: expected a percentage from 0 to 100, got '101'"),
    ({"seed": 1, "test1_success_pct": 50, "solves_all_scenes": ""},
     r"line 2, column solves_all_scenes: expected 0 or 1, got ''"),
    ({"seed": 1, "test1_success_pct": 50, "solves_all_scenes": 1, "test1_scene1_pct": 50, "test1_scene2_pct": "",
      "test1_scene3_pct": 50}, r"line 2, column test1_scene2_pct: expected a percentage, got ''"),
    ({"seed": 1, "test1_agent": "", "test1_success_pct": "", "solves_all_scenes": 1},
     r"line 2, column solves_all_scenes: expected nothing, since the row has no test1_agent, got '1'"),
])
def test_a_bad_value_is_refused_with_its_file_line_and_column(tmp_path, row, message):
    table = write_runs_csv(tmp_path / RUNS_CSV, [row])
    with pytest.raises(RunsCsvError, match=f"{RUNS_CSV}, {message}"):
        read_runs_csv(table)


def test_a_bad_table_is_refused_with_what_was_expected(tmp_path):
    with pytest.raises(RunsCsvError, match=r"missing.csv: no such file \(expected the runs.csv of `roadevo campaign`"):
        read_runs_csv(tmp_path / "missing.csv")
    with pytest.raises(RunsCsvError, match="is a folder"):
        read_runs_csv(tmp_path)
    columns = tmp_path / "columns.csv"
    columns.write_text("variant,seed\nv,1\n")
    with pytest.raises(RunsCsvError, match="columns.csv: no column test1_agent, test1_success_pct, solves_all_scenes "
                                             r"\(.*it has variant, seed\)"):
        read_runs_csv(columns)
    twice = write_runs_csv(tmp_path / "twice.csv", [{"seed": 1}, {"seed": 2}, {"seed": 1}])
    with pytest.raises(RunsCsvError, match=r"twice.csv, line 4: variant v has seed 1 twice \(also line 2\)"):
        read_runs_csv(twice)
    # the same seed in two variants is two runs
    assert len(read_runs_csv(write_runs_csv(tmp_path / "two.csv", [{"seed": 1}, {"variant": "w", "seed": 1}]))) == 2
