"""experiments/test2_polarity.py on a hand-made figure6.csv."""

import pytest

from helpers import FIGURE6_HEADER as HEADER, load_experiment


def test_one_way_pairs_their_polarity_and_the_exact_null(tmp_path, capsys):
    """Grey levels: grass 0.31, sand 0.617, asphalt1 0.223, asphalt3 0.427. Agent 1-5 follows
    grass on sand and asphalt1 on asphalt3 one way (both darker roads) and sand/asphalt1 both
    ways; 2-3 follows sand on grass one way (a lighter road)."""
    script = load_experiment("test2_polarity")
    d = tmp_path / "test2"
    d.mkdir()
    (d / "figure6.csv").write_text(HEADER +
                                   "1-5,grass,sand,x,75,100,75,0,0.5,0,0.5\n"
                                   "1-5,asphalt1,asphalt3,x,75,80,75,10,0.4,0.05,0.45\n"
                                   "1-5,sand,asphalt1,x,75,60,75,60,0.3,0.3,0.6\n"
                                   "2-3,grass,sand,x,75,20,75,50,0.1,0.25,0.35\n")
    pairs = script.one_way_pairs(d / "figure6.csv")
    assert pairs == {"1-5": [("grass", True), ("asphalt1", True)], "2-3": [("sand", False)]}
    # max(K, 2 - K) is 2 with probability 1/2, and 1-5's pair of darker roads is such a 2
    assert script.majority_sum_p_value([2, 1], 3) == pytest.approx(0.5)
    assert script.majority_sum_p_value([2, 1], 2) == pytest.approx(1.0)
    assert script.majority_sum_p_value([3], 3) == pytest.approx(0.25)  # all three alike: 2 of 8 outcomes
    assert script.main([str(d), "--out", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "3 pairs followed one way only, 2 with the darker road; 3 of 3 in their agent's majority polarity" in out
    assert "P(at least that many) = 0.5" in out and "1 agents follow roads of more than one texture one way only, 1 of them" in out
    assert "| 1-5 | 2 | 2 | 0 | asphalt1 grass |" in (tmp_path / "out" / "polarity.md").read_text()


def test_a_folder_without_figure6_is_refused(tmp_path):
    script = load_experiment("test2_polarity")
    with pytest.raises(SystemExit, match="no figure6.csv"):
        script.main([str(tmp_path), "--out", str(tmp_path / "out")])
