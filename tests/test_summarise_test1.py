"""experiments/summarise_test1.py on two committed lab runs: grouped by reading, or by --group."""

import csv
from pathlib import Path

import pytest

from helpers import load_experiment

ROOT = Path(__file__).resolve().parents[1]
CAMPAIGN = ROOT / "docs" / "results" / "lab-campaign" / "dynamic"
RUNS = [CAMPAIGN / "seed-111", CAMPAIGN / "seed-113"]


def groups(out: Path) -> list[tuple[str, str, str]]:
    with open(out / "runs.csv", newline="") as f:
        return [(r["variant"], r["seed"], r["solves_all_scenes"]) for r in csv.DictReader(f)]


def test_runs_are_grouped_by_reading_unless_a_group_names_their_folder(tmp_path):
    script = load_experiment("summarise_test1")
    script.main([*map(str, RUNS), "--baseline", "lab", "--out", str(tmp_path / "by-reading")])
    assert groups(tmp_path / "by-reading") == [("lab", "111", "0"), ("lab", "113", "0")]
    assert (tmp_path / "by-reading" / "lab" / "table2.md").exists()

    script.main([str(RUNS[0]), str(RUNS[1]), "--group", f"campaign={CAMPAIGN}", "--baseline", "campaign",
                 "--out", str(tmp_path / "grouped")])
    assert groups(tmp_path / "grouped") == [("campaign", "111", "0"), ("campaign", "113", "0")]
    assert "| campaign | 2 | 2000 |" in (tmp_path / "grouped" / "readings.md").read_text()
    assert not (tmp_path / "grouped" / "lab").exists()


def test_a_malformed_group_is_refused():
    script = load_experiment("summarise_test1")
    with pytest.raises(SystemExit, match="expected NAME=FOLDER"):
        script.main([str(RUNS[0]), "--group", "no-folder", "--out", "unused"])


def test_p_values_are_never_written_as_zero():
    script = load_experiment("summarise_test1")
    assert script.p_value(0.0123) == "0.012" and script.p_value(9.8e-05) == "9.8e-05" and script.p_value(1.0) == "1.000"
