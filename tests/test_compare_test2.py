"""experiments/compare_test2.py on hand-made test2.csv files."""

import pytest

from helpers import load_experiment

HEADER = "agent,source,pairs,success_pct,pairs_solved,pairs_both_ways,pairs_one_way_only,best_pairs,sand_asphalt2_pct\n"


def _test2_csv(path, rows: list[tuple[float, int, int]]):
    path.write_text(HEADER + "".join(f"{k}-1,x,15,{s},0,{both},{one},x,\n" for k, (s, both, one) in enumerate(rows)))
    return path


def test_medians_totals_and_the_exact_rank_sum_test(tmp_path, capsys):
    script = load_experiment("compare_test2")
    a = _test2_csv(tmp_path / "a.csv", [(50.0, 5, 1), (60.0, 6, 0), (40.0, 4, 2)])
    b = _test2_csv(tmp_path / "b.csv", [(10.0, 1, 3), (20.0, 2, 3), (30.0, 3, 3)])
    assert script.main([str(a), str(b), "--names", "x", "y"]) == 0
    out = capsys.readouterr().out
    # every x above every y: U = 9, the most extreme of the C(6, 3) = 20 splits each way, p = 2/20
    assert "| pairs followed both ways | 5, 15 | 2, 6 | 0.100 |" in out
    # one way only: x 0, 1, 2 all below y's 3s -> also the extreme split, ties only within y
    assert "| pairs followed one way only | 1, 3 | 3, 9 |" in out
    assert "| Test II success % | 50.0 | 20.0 | 0.100 |" in out


def test_an_old_test2_csv_without_the_ways_columns_is_refused(tmp_path):
    script = load_experiment("compare_test2")
    old = tmp_path / "old.csv"
    old.write_text("agent,source,pairs,success_pct,pairs_solved,best_pairs,sand_asphalt2_pct\n1-1,x,15,50,3,x,\n")
    with pytest.raises(SystemExit, match="old.csv: missing column.*pairs_both_ways, pairs_one_way_only; rerun"):
        script.read_measures(old)
