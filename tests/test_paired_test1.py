"""experiments/paired_test1.py on a hand-made summarise_test1.py runs.csv."""

import pytest

from helpers import load_experiment

HEADER = "variant,seed,test1_agent,test1_success_pct,solves_all_scenes\n"


def _runs(path, rows):
    path.write_text(HEADER + "".join(",".join(map(str, row)) + "\n" for row in rows))
    return path


def test_seeds_pair_and_both_counts_follow_by_hand(tmp_path, capsys):
    script = load_experiment("paired_test1")
    runs = _runs(tmp_path / "runs.csv", [
        ("base", 1, "1-10", 40.0, 0), ("base", 2, "2-20", 60.0, 1), ("base", 3, "3-30", 50.0, 0),
        ("base", 4, "4-40", 30.0, 0), ("base", 9, "9-90", 70.0, 1),
        ("new", 1, "1-11", 55.0, 1), ("new", 2, "2-21", 45.0, 0), ("new", 3, "3-31", 50.0, 0),
        ("new", 4, "4-41", 65.0, 1), ("new", 5, "5-51", 80.0, 1), ("new", 6, "", "", ""),
    ])
    result = script.compare(*(script.runs_by_variant(runs)[v] for v in ("base", "new")))
    # seeds 1-4 pair: higher at 1 and 4, lower at 2, tied at 3; solving: only new at 1 and 4, only base at 2
    assert result["seeds"] == [1, 2, 3, 4] and result["unpaired"] == [5, 9]
    assert (result["higher"], result["lower"], result["tied"]) == (2, 1, 1)
    assert (result["solve_both"], result["solve_only_baseline"], result["solve_only_other"], result["solve_neither"]) == (0, 1, 2, 1)
    assert result["sign_p"] == pytest.approx(1.0) and result["mcnemar_p"] == pytest.approx(1.0)
    assert script.main([str(runs), "--baseline", "base"]) == 0
    out = capsys.readouterr().out
    assert ("new against base on 4 seeds: best Test I higher in 2, lower in 1, the same in 1 (sign test p = 1.000); "
            "solve all three scenes in both 0, only base 1, only new 2, neither 1 (McNemar p = 1.000)") in out
    assert "| 2 | 2-20 | 60.0 % | yes | 2-21 | 45.0 % | no |" in out
    assert "left out, on one side only: seeds 5, 9" in out


def test_reach_counts_the_paired_seeds_at_or_above_the_line_on_each_side(tmp_path, capsys):
    script = load_experiment("paired_test1")
    runs = _runs(tmp_path / "runs.csv", [
        ("base", 1, "1-10", 90.0, 1), ("base", 2, "2-20", 89.9, 1), ("base", 7, "7-70", 99.0, 1),
        ("new", 1, "1-11", 95.0, 1), ("new", 2, "2-21", 91.0, 1), ("new", 3, "3-31", 99.0, 1),
    ])
    # seed 7 and 3 are unpaired, so they count on neither side; 90.0 itself reaches 90
    result = script.compare(*(script.runs_by_variant(runs)[v] for v in ("base", "new")), reach_pct=90)
    assert (result["reach_baseline"], result["reach_other"]) == (1, 2)
    assert "reach_other" not in script.compare(*(script.runs_by_variant(runs)[v] for v in ("base", "new")))
    assert script.main([str(runs), "--baseline", "base", "--reach", "90"]) == 0
    # Wilson 95 %: 1 of 2 is 9.5-90.5 %, 2 of 2 is 34.2-100 %
    assert "best Test I agent at 90 % or more: base 1 of 2 (95 % 9–91 %), new 2 of 2 (95 % 34–100 %)" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        script.main([str(runs), "--baseline", "base", "--reach", "101"])
    assert "--reach: expected a percentage from 0 to 100, got 101" in capsys.readouterr().err


def test_six_wins_of_six_are_significant(tmp_path, capsys):
    script = load_experiment("paired_test1")
    runs = _runs(tmp_path / "runs.csv", [row for s in range(6)
                                         for row in (("a", s, f"{s}-1", 10.0, 0), ("b", s, f"{s}-2", 20.0, 0))])
    assert script.main([str(runs), "--baseline", "a"]) == 0
    assert "higher in 6, lower in 0, the same in 0 (sign test p = 0.031)" in capsys.readouterr().out  # 2 / 2**6


def test_bad_input_is_refused_with_the_file_and_what_was_expected(tmp_path):
    script = load_experiment("paired_test1")
    with pytest.raises(SystemExit, match="missing.csv: no such file"):
        script.runs_by_variant(tmp_path / "missing.csv")
    no_column = tmp_path / "cols.csv"
    no_column.write_text("variant,seed\nbase,1\n")
    with pytest.raises(SystemExit, match="cols.csv: no column test1_agent, test1_success_pct, solves_all_scenes"):
        script.runs_by_variant(no_column)
    bad = _runs(tmp_path / "bad.csv", [("base", 1, "1-10", 40.0, "yes")])
    with pytest.raises(SystemExit, match="bad.csv, line 2, column solves_all_scenes: expected 0 or 1, got 'yes'"):
        script.runs_by_variant(bad)
    twice = _runs(tmp_path / "twice.csv", [("base", 1, "1-10", 40.0, 0), ("base", 1, "1-12", 45.0, 0)])
    with pytest.raises(SystemExit, match="line 3: variant base has seed 1 twice"):
        script.runs_by_variant(twice)
    ok = _runs(tmp_path / "ok.csv", [("base", 1, "1-10", 40.0, 0)])
    with pytest.raises(SystemExit, match=r"no variant 'other' \(it has base\)"):
        script.main([str(ok), "--baseline", "other"])
    with pytest.raises(SystemExit, match="new and base share no seed"):
        script.main([str(_runs(tmp_path / "apart.csv", [("base", 1, "1-10", 40.0, 0), ("new", 2, "2-2", 1.0, 0)])),
                     "--baseline", "base"])


def test_it_reads_what_summarise_test1_writes(tmp_path, capsys):
    """The column contract, on two committed runs of seed 203 that differ in the scene contrast only."""
    from pathlib import Path

    results = Path(__file__).resolve().parents[1] / "docs" / "results"
    at_06, at_04 = results / "high-contrast-2000" / "high-contrast", results / "contrast-0.4-2000" / "contrast-0.4"
    load_experiment("summarise_test1").main([str(at_06 / "seed-203"), str(at_04 / "seed-203"),
                                             "--group", f"0.6={at_06}", "--group", f"0.4={at_04}",
                                             "--baseline", "0.6", "--out", str(tmp_path)])
    capsys.readouterr()
    assert load_experiment("paired_test1").main([str(tmp_path / "runs.csv"), "--baseline", "0.6"]) == 0
    out = capsys.readouterr().out
    # docs/results.md, "Other contrasts": 203-1859 at 51.6 % against 203-1892 at 71.6 %, which solves
    assert "| 203 | 203-1859 | 51.6 % | no | 203-1892 | 71.6 % | yes |" in out
    assert "0.4 against 0.6 on 1 seed: best Test I higher in 1, lower in 0, the same in 0" in out


def test_with_the_escaped_column_escapes_pair_too(tmp_path, capsys):
    script = load_experiment("paired_test1")
    runs = tmp_path / "runs.csv"
    runs.write_text("variant,seed,test1_agent,test1_success_pct,solves_all_scenes,escaped\n"
                    "base,1,1-1,1.3,0,0\nbase,2,2-1,1.3,0,0\nbase,3,3-1,40.0,0,1\nbase,4,4-1,1.3,0,0\n"
                    "new,1,1-2,50.0,0,1\nnew,2,2-2,60.0,1,1\nnew,3,3-2,1.3,0,0\nnew,4,4-2,1.3,0,0\n")
    result = script.compare(*(script.runs_by_variant(runs)[v] for v in ("base", "new")))
    # escaped: only new at 1 and 2, only base at 3, neither at 4; McNemar on 2 against 1: p = 1
    assert (result["escape_both"], result["escape_only_baseline"], result["escape_only_other"],
            result["escape_neither"]) == (0, 1, 2, 1)
    assert result["escape_mcnemar_p"] == pytest.approx(1.0)
    assert script.main([str(runs), "--baseline", "base"]) == 0
    assert "escape the blind driver in both 0, only base 1, only new 2, neither 1 (McNemar p = 1.000)" in capsys.readouterr().out
    # without the column (the hand-made files above) there is no escape line
    ok = _runs(tmp_path / "ok.csv", [("base", 1, "1-10", 40.0, 0), ("new", 1, "1-11", 45.0, 0)])
    assert "escape_both" not in script.compare(*(script.runs_by_variant(ok)[v] for v in ("base", "new")))
    bad = tmp_path / "bad.csv"
    bad.write_text("variant,seed,test1_agent,test1_success_pct,solves_all_scenes,escaped\nbase,1,1-1,1.3,0,yes\n")
    with pytest.raises(SystemExit, match="bad.csv, line 2, column escaped: expected 0 or 1, got 'yes'"):
        script.runs_by_variant(bad)


def test_eight_escapes_against_none_are_significant(tmp_path):
    script = load_experiment("paired_test1")
    runs = tmp_path / "runs.csv"
    runs.write_text("variant,seed,test1_agent,test1_success_pct,solves_all_scenes,escaped\n"
                    + "".join(f"a,{s},{s}-1,1.3,0,0\nb,{s},{s}-2,30.0,0,1\n" for s in range(8)))
    result = script.compare(*(script.runs_by_variant(runs)[v] for v in ("a", "b")))
    assert result["escape_only_other"] == 8 and result["escape_mcnemar_p"] == pytest.approx(2 / 2 ** 8)


def test_with_the_scene_columns_the_worst_scenes_pair_too(tmp_path, capsys):
    script = load_experiment("paired_test1")
    runs = tmp_path / "runs.csv"
    runs.write_text("variant,seed,test1_agent,test1_success_pct,solves_all_scenes,"
                    "test1_scene1_pct,test1_scene2_pct,test1_scene3_pct\n"
                    "base,1,1-1,60.0,1,70.0,60.0,50.0\nbase,2,2-1,40.0,0,0.0,60.0,60.0\nbase,3,3-1,50.0,0,40.0,50.0,60.0\n"
                    "new,1,1-2,40.0,0,80.0,40.0,0.0\nnew,2,2-2,30.0,0,30.0,30.0,30.0\nnew,3,3-2,70.0,1,90.0,40.0,80.0\n")
    result = script.compare(*(script.runs_by_variant(runs)[v] for v in ("base", "new")))
    # worst scenes: 50 against 0 (lower), 0 against 30 (higher), 40 against 40 (tied), though best Test I
    # is lower, lower and higher
    assert (result["worst_higher"], result["worst_lower"], result["worst_tied"]) == (1, 1, 1)
    assert (result["higher"], result["lower"], result["tied"]) == (1, 2, 0)
    assert result["worst_sign_p"] == pytest.approx(1.0)
    assert script.main([str(runs), "--baseline", "base"]) == 0
    assert "best Test I agent's worst scene higher in 1, lower in 1, the same in 1 (sign test p = 1.000)" in capsys.readouterr().out
    ok = _runs(tmp_path / "ok.csv", [("base", 1, "1-10", 40.0, 0), ("new", 1, "1-11", 45.0, 0)])
    assert "worst_higher" not in script.compare(*(script.runs_by_variant(ok)[v] for v in ("base", "new")))
    bad = tmp_path / "bad.csv"
    bad.write_text("variant,seed,test1_agent,test1_success_pct,solves_all_scenes,"
                   "test1_scene1_pct,test1_scene2_pct,test1_scene3_pct\nbase,1,1-1,1.3,0,1.3,,1.3\n")
    with pytest.raises(SystemExit, match="bad.csv, line 2, column test1_scene2_pct: expected a percentage, got ''"):
        script.runs_by_variant(bad)
