"""experiments/reversal_by_texture.py: its pair rule by hand, and a small run's Test II rerun with
traces (the rerun must give the recorded successes; a run without the neuron is refused)."""

import csv

import pytest

from helpers import SMALL_RUN as SMALL, load_experiment
from roadevo.analysis.postevaluation_files import run_test2
from roadevo.config import config_from_dict
from roadevo.evolution.run import evolve


def test_pairs_switch_when_their_orderings_reverse_differently():
    script = load_experiment("reversal_by_texture")
    rows = [dict(agent="a", road=r, ground=g, trials=1, reversed_pct=rev, success_pct=s) for r, g, rev, s in [
        ("grass", "sand", 100.0, 90.0), ("sand", "grass", 0.0, 60.0),     # switches, followed both ways
        ("grass", "asphalt1", 80.0, 90.0), ("asphalt1", "grass", 20.0, 10.0),  # switches (60 points), one way
        ("sand", "asphalt1", 50.0, 90.0), ("asphalt1", "sand", 0.0, 90.0),  # 50 points: not more than SWITCH
    ]]
    s = script.pair_summary(rows)
    assert (s["pairs"], s["switching"], s["switching_both_ways"]) == (3, 2, 1)
    assert s["switching_pairs"] == "asphalt1/grass; grass/sand" and s["reversed_pct"] == pytest.approx(250 / 6, abs=0.05)


def test_a_small_run_reruns_its_test2_with_traces_and_a_run_without_the_neuron_is_refused(tmp_path, capsys):
    script = load_experiment("reversal_by_texture")
    with_neuron = tmp_path / "with"
    evolve(config_from_dict({**SMALL, "trial": {**SMALL["trial"], "reversal_neuron": True}}), with_neuron)
    run_test2([f"{with_neuron}:5"], 1, with_neuron / "test2", quiet=True)
    assert script.main([str(with_neuron), "--out", str(tmp_path / "out")]) == 0
    with open(tmp_path / "out" / "reversal-by-texture.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 30 and {r["trials"] for r in rows} == {"1"}  # 15 pairs, both orderings, one road each
    assert all(0.0 <= float(r["reversed_pct"]) <= 100.0 for r in rows)
    assert "of 15 |" in capsys.readouterr().out
    # a test2.csv that does not match the rerun is refused
    trials = (with_neuron / "test2" / "test2.csv").read_text().splitlines()
    head, first = trials[0].split(","), trials[1].split(",")
    first[head.index("success")] = str(1 - int(first[head.index("success")]))
    (with_neuron / "test2" / "test2.csv").write_text("\n".join([trials[0], ",".join(first), *trials[2:]]) + "\n")
    with pytest.raises(SystemExit, match="the rerun differs from its test2.csv in 1 trials"):
        script.reversal_by_ordering(with_neuron)
    without = tmp_path / "without"
    evolve(config_from_dict(SMALL), without)
    run_test2([f"{without}:5"], 1, without / "test2", quiet=True)
    with pytest.raises(SystemExit, match="has no reversal neuron"):
        script.reversal_by_ordering(without)
    with pytest.raises(SystemExit, match="no finished Test II"):
        script.reversal_by_ordering(tmp_path)
