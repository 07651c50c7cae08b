"""experiments/paired_perception.py on hand-made perception.csv files."""

import pytest

from helpers import load_experiment

HEADER = "agent,scene,noise_channel,alpha,beta,gamma,noise_weight,informative_weights,settle_steps_median,success_pct,dynamic\n"


def _perception(path, agents: dict[str, int]):
    """A perception.csv with three scene rows per agent, each carrying the agent's flag."""
    path.write_text(HEADER + "".join(f"{label},{scene},R,0,0.5,0.5,0,x,1,50,{flag}\n"
                                     for label, flag in agents.items() for scene in (1, 2, 3)))
    return path


def test_seeds_pair_and_the_discordant_ones_are_counted(tmp_path, capsys):
    script = load_experiment("paired_perception")
    a = _perception(tmp_path / "a.csv", {"1-10": 1, "2-20": 0, "3-30": 0, "4-40": 1, "9-90": 1})
    b = _perception(tmp_path / "b.csv", {"v/1-11": 1, "v/2-21": 1, "v/3-31": 1, "v/4-41": 0, "v/5-51": 0})
    assert script.dynamic_by_seed(b) == {1: ("v/1-11", True), 2: ("v/2-21", True), 3: ("v/3-31", True),
                                         4: ("v/4-41", False), 5: ("v/5-51", False)}
    assert script.main([str(a), str(b), "--names", "x", "y"]) == 0
    out = capsys.readouterr().out
    # seeds 1-4 pair: both 1, only x 1 (seed 4), only y 2 (seeds 2, 3); 1 + 2 discordant -> p = 1
    assert "4 seeds: dynamic in both 1, only at x 1, only at y 2, in neither 0; sign test on the 3 discordant seeds p = 1.000" in out
    assert "| 2 | 2-20 | no | v/2-21 | yes |" in out
    assert "left out, in one file only: seeds 5, 9" in out


def test_a_bad_flag_and_two_agents_of_one_seed_are_refused(tmp_path):
    script = load_experiment("paired_perception")
    bad = tmp_path / "bad.csv"
    bad.write_text(HEADER + "1-10,1,R,0,0.5,0.5,0,x,1,50,yes\n")
    with pytest.raises(SystemExit, match=r"bad.csv, line 2: 'dynamic' must be 0 or 1, got 'yes'"):
        script.dynamic_by_seed(bad)
    two = _perception(tmp_path / "two.csv", {"a/1-10": 1, "b/1-12": 0})
    with pytest.raises(SystemExit, match="seed 1 has two agents, a/1-10 and b/1-12"):
        script.dynamic_by_seed(two)
    with pytest.raises(SystemExit, match="missing.csv: no such file"):
        script.dynamic_by_seed(tmp_path / "missing.csv")
