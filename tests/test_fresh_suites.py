"""experiments/fresh_suites.py on two tiny runs, and its measures on hand-made rows."""

import csv

import pytest

from helpers import load_experiment

from roadevo.analysis import tables
from roadevo.campaigns.runs_csv import RunsCsvRow
from roadevo.config import config_from_dict
from roadevo.evolution.run import evolve

TINY = {"generations": 2, "ga": {"population": 6, "elites": 1, "parents": 3}, "trial": {"max_steps": 30},
        "run": {"checkpoint_seconds": 0.0}}
HEADER = ("variant,seed,run_dir,test1_agent,test1_success_pct,solves_all_scenes,"
          "test1_scene1_pct,test1_scene2_pct,test1_scene3_pct\n")


@pytest.fixture(scope="module")
def runs_csv(tmp_path_factory):
    root = tmp_path_factory.mktemp("fresh")
    for seed in (3, 4):
        evolve(config_from_dict({**TINY, "seed": seed}), root / "runs" / f"seed-{seed}")
    (root / "overview").mkdir()
    path = root / "overview" / "runs.csv"
    path.write_text(HEADER + "g,3,../runs/seed-3,3-1,60.0,1,50.0,60.0,70.0\n"
                    "g,4,../runs/seed-4,4-0,10.0,0,10.0,10.0,10.0\n")
    return path


def test_each_agent_is_scored_on_the_fresh_suites_and_read_back_on_a_rerun(runs_csv, tmp_path, monkeypatch, capsys):
    script = load_experiment("fresh_suites")
    out = tmp_path / "out"
    assert script.main([str(runs_csv), "--seeds", "2014", "2015", "--out", str(out), "--quiet"]) == 0
    with open(out / "runs.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [(r["agent"], r["default_pct"], r["default_solves"], r["fresh_trials"]) for r in rows] == [
        ("3-1", "60", "1", "450"), ("4-0", "10", "0", "450")]
    for r, seed_gen in zip(rows, ((3, 1), (4, 0))):
        trials = [t for s in (2014, 2015) for t in tables.read_trials_csv(out / "trials" / "g" / f"suite-{s}" / "test1.csv")
                  if t["agent"] == r["agent"]]
        assert {int(t["generation"]) for t in trials} == {seed_gen[1]}
        assert float(r["fresh_pct"]) == pytest.approx(100 * sum(float(t["success"]) for t in trials) / 450)
        scene2 = [float(t["success"]) for t in trials if int(t["scene"]) == 2]
        assert len(scene2) == 150 and float(r["fresh_scene2_pct"]) == pytest.approx(100 * sum(scene2) / 150)
    assert (out / "fresh-suites.png").stat().st_size > 0
    assert "| g | 2 | 1 |" in (out / "fresh-suites.md").read_text()
    monkeypatch.setattr(script, "run_test1", lambda *a, **k: pytest.fail("a finished suite was run again"))
    assert script.main([str(runs_csv), "--seeds", "2014", "2015", "--out", str(out), "--quiet"]) == 0
    (out / "trials" / "g" / "suite-2014" / "postevaluation.json").write_text('{"suite_seed": 2013, "agents": []}')
    with pytest.raises(SystemExit, match="another test is there"):
        script.main([str(runs_csv), "--seeds", "2014", "2015", "--out", str(out), "--quiet"])


@pytest.mark.parametrize("argv, message", [
    (["--seeds", "2013"], "expected distinct seeds other than the default suite's 2013"),
    (["--seeds", "2014", "2014"], "expected distinct seeds"),
    (["--groups", "nope"], "no group nope (it has g)"),
])
def test_bad_arguments_are_refused(runs_csv, tmp_path, argv, message):
    script = load_experiment("fresh_suites")
    with pytest.raises(SystemExit, match=message.replace("(", r"\(").replace(")", r"\)")):
        script.main([str(runs_csv), "--out", str(tmp_path / "o"), "--quiet", *argv])


def test_group_summary_counts_by_hand():
    script = load_experiment("fresh_suites")
    rows = [{"default_solves": d, "fresh_solves": f, "default_pct": dp, "fresh_pct": fp}
            for d, f, dp, fp in [(1, 0, 60.0, 45.0), (1, 1, 80.0, 78.0), (0, 0, 20.0, 22.0), (0, 1, 49.0, 51.0),
                                 (1, 0, 55.0, 40.0)]]
    s = script.group_summary(rows)
    assert (s["runs"], s["default_solves"], s["fresh_solves"], s["lost"], s["gained"]) == (5, 3, 2, 2, 1)
    assert s["mcnemar_p"] == pytest.approx(1.0)  # 2 against 1 of 3 discordant runs
    assert s["median_change"] == pytest.approx(-2.0) and (s["up"], s["down"]) == (2, 3)
    assert s["sign_p"] == pytest.approx(1.0) and (s["default_best"], s["fresh_best"]) == (80.0, 78.0)


def test_the_verdicts_pool_the_fresh_suites_and_each_suite_alone_is_judged_on_its_own(monkeypatch, tmp_path):
    """An agent that succeeds in every trial of one fresh suite and none of the other: 50 % in
    every scene over both (solves, at the rule's line), one suite solved alone and one not."""
    script = load_experiment("fresh_suites")
    rows = {seed: [{"agent": "1-5", "scene": scene, "success": float(seed == 2014)} for scene in (1, 2, 3) for _ in range(75)]
            for seed in (2014, 2015)}
    monkeypatch.setattr(script, "fresh_trials", lambda group, runs, seeds, trials_dir: rows)
    run = RunsCsvRow(table=tmp_path / "runs.csv", line=2, variant="g", seed=1, run_dir=tmp_path, escaped=True,
                     follower=True, test1_agent="1-5", test1_success_pct=40.0,
                     test1_scene_pct={1: 40.0, 2: 40.0, 3: 40.0}, solves_all_scenes=False, columns={})
    [out] = script.measure({"g": [run]}, (2014, 2015), tmp_path, quiet=True)
    assert out["fresh_pct"] == 50.0 and out["fresh_scene3_pct"] == 50.0 and out["fresh_solves"] == 1
    assert (out["solves_suite_2014"], out["solves_suite_2015"]) == (1, 0)
    text = script.markdown([out], (2014, 2015))
    assert "| g | 1 | 0 | 1 | 0 |" in text  # each suite alone
    assert "| g | 1 | 0 | 1 (0.21–1.00) | 0, 1 (p = 1.000) | +10.0 points (1, 0; p = 1.000) | 40.0 %, 50.0 % |" in text
