"""experiments/summarise_test2.py on a hand-made figure6.csv."""

import pytest

from helpers import FIGURE6_HEADER as HEADER, load_experiment


def _test2_dir(tmp_path, rows: str):
    """A Test II output directory holding only a figure6.csv of ``rows``."""
    d = tmp_path / "test2"
    d.mkdir()
    (d / "figure6.csv").write_text(HEADER + rows)
    return d


def test_success_pairs_solved_and_the_unsolvable_pair(tmp_path, capsys):
    script = load_experiment("summarise_test2")
    d = _test2_dir(tmp_path, "1-5,grass,sand,x,75,100,75,80,0.5,0.4,0.9\n"
                             "1-5,sand,asphalt2,x,75,10,75,0,0.05,0,0.05\n"
                             "1-5,grass,asphalt1,x,75,50,75,50,0.25,0.25,0.5\n")
    assert script.main([str(d), "--out", str(tmp_path / "out")]) == 0
    row = script.agent_summaries(d / "figure6.csv")[0]
    assert row["success_pct"] == pytest.approx(100 * (0.9 + 0.05 + 0.5) / 3)
    assert row["pairs_solved"] == 2  # 0.5 counts
    assert row["sand_asphalt2_pct"] == "10 / 0"
    assert row["best_pairs"].startswith("grass/sand 90 %; grass/asphalt1 50 %")
    assert "| 1-5 | 48.3 | 2 |" in capsys.readouterr().out
    assert (tmp_path / "out" / "figure6-1-5.png").stat().st_size > 0


def test_the_figure_is_of_the_agent_with_the_best_test2(tmp_path):
    script = load_experiment("summarise_test2")
    for name, rows in [("a", "1-5,grass,sand,x,75,20,75,20,0.1,0.1,0.2\n"),
                       ("b", "2-9,grass,sand,x,75,60,75,40,0.3,0.2,0.5\n3-1,grass,sand,x,75,0,75,0,0,0,0\n")]:
        (tmp_path / name).mkdir()
        (tmp_path / name / "figure6.csv").write_text(HEADER + rows)
    assert script.main([str(tmp_path / "a"), str(tmp_path / "b"), "--out", str(tmp_path / "out")]) == 0
    assert sorted(p.name for p in (tmp_path / "out").glob("*.png")) == ["figure6-2-9.png"]
    assert script.figure6_rows(tmp_path / "b" / "figure6.csv", "2-9")[0]["dark_portion"] == 0.3


def test_a_folder_without_figure6_is_refused(tmp_path):
    script = load_experiment("summarise_test2")
    with pytest.raises(SystemExit, match="no figure6.csv"):
        script.main([str(tmp_path), "--out", str(tmp_path / "out")])


def test_pairs_followed_both_ways_and_one_way_only(tmp_path):
    """Each ordering on its own: 100 / 80 and 50 / 50 both ways, 90 / 20 one way (solved on its
    mean, 0.55), 10 / 0 neither."""
    script = load_experiment("summarise_test2")
    d = _test2_dir(tmp_path, "1-5,grass,sand,x,75,100,75,80,0.5,0.4,0.9\n"
                             "1-5,grass,asphalt1,x,75,50,75,50,0.25,0.25,0.5\n"
                             "1-5,sand,blue-asphalt,x,75,90,75,20,0.45,0.1,0.55\n"
                             "1-5,sand,asphalt2,x,75,10,75,0,0.05,0,0.05\n")
    row = script.agent_summaries(d / "figure6.csv")[0]
    assert (row["pairs_solved"], row["pairs_both_ways"], row["pairs_one_way_only"]) == (3, 2, 1)
    assert "| 1-5 | 50.0 | 3 | 2 | 1 |" in script.markdown([row])
