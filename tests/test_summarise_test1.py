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


def test_agents_meeting_the_rule_count_every_agent_at_50_percent_in_each_scene():
    script = load_experiment("summarise_test1")

    def trials(agent, successes_by_scene):
        return [{"agent": agent, "run": 1, "generation": int(agent), "scene": scene, "success": int(k < wins),
                 "tiles_traversed_pct": 0.0} for scene, wins in successes_by_scene.items() for k in range(4)]

    rows = (trials("1", {1: 2, 2: 4, 3: 3})      # 50 % counts
            + trials("2", {1: 4, 2: 4, 3: 1})    # best overall, but 25 % in scene 3
            + trials("3", {1: 1, 2: 1, 3: 1}))
    assert script.agents_meeting_the_rule(rows) == 1


def test_runs_md_counts_the_agents_meeting_the_rule(tmp_path):
    script = load_experiment("summarise_test1")
    script.main([str(RUNS[1]), "--baseline", "lab", "--out", str(tmp_path)])
    with open(tmp_path / "runs.csv", newline="") as f:
        (row,) = csv.DictReader(f)
    assert row["test1_agents"] == "100" and int(row["test1_agents_meeting_rule"]) == 0  # 113-1214 misses scene 2 by 0.7
    assert "| 0 of 100 | 32.6 |" in (tmp_path / "runs.md").read_text()
    assert float(row["test2_success_pct"]) == pytest.approx(32.5778, abs=1e-4)  # its test2/figure6.csv, by hand
    assert "| 32.6 % (113-1214; Test II in 1 of 1 runs) |" in (tmp_path / "readings.md").read_text()


def test_a_run_without_test2_has_an_empty_test2_cell(tmp_path):
    script = load_experiment("summarise_test1")
    assert script.test2_of(tmp_path, "1-5") == ""


def test_each_reading_file_is_told_apart_from_every_other_by_what_it_fixes():
    """reading_of names a run by its reading file: no two files may look alike (e.g. lab and
    lab-absolute-angles differ only in environments.tile_angles, lab and lab-high-contrast in
    environments.scene_contrast)."""
    script = load_experiment("summarise_test1")
    keys = {path.stem: script.reading_key(script.load_config(path)) for path in sorted(script.READINGS.glob("*.toml"))}
    assert len(set(keys.values())) == len(keys) and {"lab-absolute-angles", "lab-high-contrast"} <= set(keys)


def test_a_retest_directory_judges_the_runs_it_names_instead_of_their_own_test1(tmp_path):
    """--retest: run 113's agents 'tested again' (here: every trial a success) replace its own
    Test I; run 111, not named there, keeps its own."""
    import json

    script = load_experiment("summarise_test1")
    retest = tmp_path / "retest"
    retest.mkdir()
    with open(RUNS[1] / "test1" / "test1.csv", newline="") as f:
        own = list(csv.DictReader(f))
    first_agent = own[0]["agent"]
    rows = [r | {"agent": "113-7", "generation": "7", "success": "1", "tiles_traversed_pct": "100.0"}
            for r in own if r["agent"] == first_agent]
    with open(retest / "test1.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    (retest / "postevaluation.json").write_text(json.dumps({"agents": [{"label": "113-7", "run": str(RUNS[1]), "generation": 7}]}))
    script.main([*map(str, RUNS), "--retest", str(retest), "--baseline", "lab", "--out", str(tmp_path / "out")])
    with open(tmp_path / "out" / "runs.csv", newline="") as f:
        by_seed = {r["seed"]: r for r in csv.DictReader(f)}
    assert (by_seed["113"]["test1_agent"], by_seed["113"]["solves_all_scenes"], by_seed["113"]["test1_agents"]) == ("113-7", "1", "1")
    assert by_seed["111"]["test1_agents"] == "100" and by_seed["111"]["solves_all_scenes"] == "0"
