import csv
import json

import numpy as np
import pytest
from PIL import Image

from helpers import straight_driver_genome
from roadevo.analysis import tables
from roadevo.cli.main import main
from roadevo.config import config_from_dict
from roadevo.errors import TextureError, UsageError
from roadevo.evaluation.agents import load_agent
from roadevo.evolution.run import evolve

TINY = {
    "seed": 3,
    "generations": 2,
    "ga": {"population": 6, "elites": 1, "parents": 3},
    "trial": {"max_steps": 30},
    "run": {"checkpoint_seconds": 0.0},
}


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("runs") / "seed-3"
    evolve(config_from_dict(TINY), d)
    return d


@pytest.fixture(scope="module")
def test1_out(tiny_run, tmp_path_factory):
    out = tmp_path_factory.mktemp("t1")
    assert main(["test1", str(tiny_run), "--top", "2", "--out", str(out), "--quiet"]) == 0
    return out


@pytest.fixture(scope="module")
def test2_out(tiny_run, tmp_path_factory):
    out = tmp_path_factory.mktemp("t2")
    np.save(out / "chosen.npy", np.load(tiny_run / "best_genomes.npy")[0])
    assert main(["test2", f"{tiny_run}:1", str(out / "chosen.npy"), "--roads", "1", "--out", str(out), "--quiet"]) == 0
    return out


def _rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _png(path):
    with Image.open(path) as im:
        assert im.format == "PNG" and im.size[0] > 300


def test_test1_records_the_suites_tile_angle_reading_and_takes_another_on_request(tiny_run, test1_out, tmp_path, monkeypatch):
    from roadevo.analysis import postevaluation_files

    assert json.loads((test1_out / "postevaluation.json").read_text())["tile_angles"] == "cumulative"  # the run's
    asked = []
    suite = postevaluation_files.test1_suite
    monkeypatch.setattr(postevaluation_files, "test1_suite", lambda **kw: asked.append(kw) or suite(**kw))
    out = tmp_path / "absolute"
    assert main(["test1", str(tiny_run), "--top", "1", "--tile-angles", "absolute", "--out", str(out), "--quiet"]) == 0
    assert asked == [{"seed": 2013, "tile_angles": "absolute"}]  # the trials themselves are drawn by the asked reading
    assert json.loads((out / "postevaluation.json").read_text())["tile_angles"] == "absolute"
    assert len(_rows(out / "test1.csv")) == 225


def test_test1_records_the_runs_scene_contrast_and_takes_another_on_request(tiny_run, test1_out, tmp_path, monkeypatch):
    from roadevo.analysis import postevaluation_files

    assert json.loads((test1_out / "postevaluation.json").read_text())["scene_contrast"] is None  # each run's own
    asked = []
    evaluate = postevaluation_files.evaluate_agents
    monkeypatch.setattr(postevaluation_files, "evaluate_agents",
                        lambda *a, **kw: asked.append(kw["scene_contrast"]) or evaluate(*a, **kw))
    out = tmp_path / "contrast"
    assert main(["test1", str(tiny_run), "--top", "1", "--scene-contrast", "0.6", "--out", str(out), "--quiet"]) == 0
    assert asked == [0.6]
    assert json.loads((out / "postevaluation.json").read_text())["scene_contrast"] == 0.6
    assert len(_rows(out / "test1.csv")) == 225
    with pytest.raises(TextureError, match=r"scene contrast 1.5: expected H - L in \[0, 1\]"):
        postevaluation_files.run_test1([tiny_run], 1, tmp_path / "never", quiet=True, scene_contrast=1.5)
    assert asked == [0.6] and not (tmp_path / "never").exists()  # refused before any work


def test_another_suite_seed_gives_a_fresh_suite_of_the_same_design_and_is_recorded(tiny_run, test1_out, test2_out, tmp_path):
    from roadevo.analysis import postevaluation_files

    assert json.loads((test1_out / "postevaluation.json").read_text())["suite_seed"] == 2013
    assert json.loads((test2_out / "postevaluation.json").read_text())["suite_seed"] == 2013
    out = tmp_path / "fresh"
    assert main(["test1", str(tiny_run), "--top", "2", "--suite-seed", "2014", "--out", str(out), "--quiet"]) == 0
    assert json.loads((out / "postevaluation.json").read_text())["suite_seed"] == 2014
    default, fresh = _rows(test1_out / "test1.csv"), _rows(out / "test1.csv")
    design = ("agent", "trial", "scene", "road_kind", "bound_or_angle", "first", "heading")
    assert [[r[k] for k in design] for r in fresh] == [[r[k] for k in design] for r in default]
    # the constant bends and the straight road are the same roads; the random roads and the noise are new
    same = [r == s for r, s in zip(default, fresh)]
    assert not all(same)
    out2 = tmp_path / "fresh-test2"
    assert main(["test2", f"{tiny_run}:1", "--roads", "1", "--suite-seed", "2014", "--out", str(out2), "--quiet"]) == 0
    assert json.loads((out2 / "postevaluation.json").read_text())["suite_seed"] == 2014
    for bad in (-1, 1.5, True):
        with pytest.raises(UsageError, match=rf"suite seed: expected an integer >= 0 \(default 2013\), got {bad!r}"):
            postevaluation_files.run_test1([tiny_run], 1, tmp_path / "never", quiet=True, suite_seed=bad)
        with pytest.raises(UsageError, match="suite seed: expected an integer >= 0"):
            postevaluation_files.run_test2([str(tiny_run)], 1, tmp_path / "never", quiet=True, suite_seed=bad)
    assert not (tmp_path / "never").exists()  # refused before any work


def test_test1_writes_trials_table2_and_figure4(test1_out):
    rows = _rows(test1_out / "test1.csv")
    assert len(rows) == 2 * 225
    assert {r["agent"] for r in rows} == {"3-0", "3-1"} and {r["run"] for r in rows} == {"3"}
    assert list(rows[0]) == ["agent", "run", "generation", "trial", "scene", "road_kind", "bound_or_angle", "first",
                             "heading", "success", "tiles_reached", "tiles_traversed_pct", "steps"]
    for r in rows:
        assert (float(r["tiles_traversed_pct"]) == 100.0) == (r["success"] == "1")
        assert 1 <= int(r["steps"]) <= 1000
    # Table 2 is what the trials file says
    summaries = tables.summarise_agents(tables.read_trials_csv(test1_out / "test1.csv"))
    assert (test1_out / "table2.md").read_text().startswith(tables.table2_markdown(summaries))
    assert [r["run_gen"] for r in _rows(test1_out / "table2.csv")] == [s.agent for s in summaries]
    fig4 = _rows(test1_out / "figure4.csv")
    assert {r["agent"] for r in fig4} == {summaries[0].agent}  # the best agent of the one run
    assert sum(int(r["trials"]) for r in fig4 if r["factor"] == "scene") == 225
    _png(test1_out / "figure4.png")
    settings = json.loads((test1_out / "postevaluation.json").read_text())
    assert settings["test"] == "I" and settings["trials_per_agent"] == 225 and settings["sensor_preset"] is None
    assert isinstance(settings["seconds"], float) and settings["seconds"] > 0
    assert sorted(a["label"] for a in settings["agents"]) == ["3-0", "3-1"] and settings["top"] == 2
    assert settings["machine"]["cpu_vendor"] and settings["machine"]["roadevo"] == settings["roadevo_version"]


def test_test1_of_one_agent_gives_its_trials_as_in_the_runs_test(tiny_run, test1_out, tmp_path):
    """RUN_DIR:GEN tests that generation's best alone: the same 225 outcomes it has among the
    run's TOP agents, whichever generation that is."""
    by_agent = {}
    for r in _rows(test1_out / "test1.csv"):
        by_agent.setdefault(r["agent"], []).append(r)
    generation = int(next(iter(by_agent))[2:])  # the run's fittest-ranked agent, "3-G"
    out = tmp_path / "one"
    assert main(["test1", f"{tiny_run}:{generation}", "--out", str(out), "--quiet"]) == 0
    rows = _rows(out / "test1.csv")
    assert {r["agent"] for r in rows} == {f"3-{generation}"}
    assert rows == by_agent[f"3-{generation}"]


def test_test2_writes_trials_and_figure6(test2_out):
    rows = _rows(test2_out / "test2.csv")
    assert len(rows) == 2 * 30
    assert {r["agent"] for r in rows} == {"3-1", "chosen"}
    assert {r["generation"] for r in rows if r["agent"] == "chosen"} == {""}
    assert len({(r["road_texture"], r["ground_texture"]) for r in rows}) == 30
    fig6 = _rows(test2_out / "figure6.csv")
    assert len(fig6) == 15 * 2 and fig6[0]["label"] == "3-1/G/S"
    _png(test2_out / "figure6.png")
    settings = json.loads((test2_out / "postevaluation.json").read_text())
    assert settings["test"] == "II" and settings["sensor_preset"] == "precise"  # Test II's default
    assert settings["trials_per_agent"] == 30 and settings["roads_per_pair"] == 1
    assert isinstance(settings["seconds"], float) and settings["seconds"] > 0
    assert settings["agents"][1] == {"label": "chosen", "run": None, "generation": None}


def test_report_links_the_tests_and_decides_the_scenes(tiny_run, test1_out, test2_out, tmp_path):
    out = tmp_path / "rep" / "report.md"
    assert main(["report", str(tiny_run), "--out", str(out), "--test1", str(test1_out), "--test2", str(test2_out), "--quiet"]) == 0
    text = out.read_text()
    _png(tmp_path / "rep" / "report-fitness.png")
    assert "![Fitness curves](report-fitness.png)" in text
    cells = [c.strip() for c in next(line for line in text.splitlines() if line.startswith("| [3]")).split("|")[1:-1]]
    assert cells[1:3] == ["dynamic", "2"] and cells[5] == load_agent(tiny_run).label
    # a two-generation agent cannot follow a road: it solves no scene
    assert all(float(v) < 50 for v in cells[6:9]) and cells[9] == "no"
    assert "dynamic: 0 of 1" in text
    assert "| Run-Gen. | Success % | Mean distance | Std. dev. |" in text
    assert "figure4.png)" in text and "figure6.png)" in text
    assert (out.parent / next(l for l in text.splitlines() if "figure6.png" in l).split("](")[1].rstrip(")")).exists()


def test_report_of_a_straight_driver_run_without_test_results(tmp_path, monkeypatch):
    # a hand-made run whose best agent drives straight: of each scene's 75 Test I trials it
    # can only succeed on the straight road from heading 0
    run = tmp_path / "runs" / "straight"
    run.mkdir(parents=True)
    (run / "generations.csv").write_text("generation,best_fitness,mean_fitness,std_fitness\n0,10.0,5.0,1.0\n1,12.5,6.0,1.5\n")
    np.save(run / "best_genomes.npy", np.stack([np.full(243, 0.5), straight_driver_genome()]))
    monkeypatch.chdir(tmp_path)
    assert main(["report", "runs/straight", "--quiet"]) == 0
    text = (tmp_path / "report.md").read_text()
    row = next(line for line in text.splitlines() if line.startswith("| [straight]"))
    assert row == "| [straight](runs/straight) | dynamic | 2 of 2000 | 12.50 | 12.50 (1) | straight-1 | 1.3 | 1.3 | 1.3 | no |"
    assert "No results in `test1`: run `roadevo test1 RUN_DIR…`" in text
    assert "No results in `test2`" in text


@pytest.mark.parametrize("argv, message", [
    (["test1", "{empty}"], "no generations.csv (not a run directory"),
    (["test1", "{empty}/nothing"], "nothing: no such run directory"),
    (["test1", "{run}", "--top", "0"], "--top must be >= 1"),
    (["test2", "{empty}/nothing.npy"], "no such run directory or genome file"),
    (["test2", "{run}:7"], "generation 7 not in the run"),
    (["test2", "{run}", "--roads", "0"], "at least one road"),
    (["test1", "{run}", "--suite-seed", "-1"], "suite seed: expected an integer >= 0 (default 2013), got -1"),
    (["test2", "{run}:1", "{run}:1"], "both labelled '3-1'"),
    (["report", "{empty}"], "no generations.csv (not a run directory"),
    (["report", "{empty}/nothing"], "nothing: no such run directory"),
    (["plot", "{empty}/nothing"], "nothing: no such run directory"),
    (["evolve", "--resume", "--out", "{empty}/nothing"], "nothing: no such run directory"),
])
def test_bad_input_is_refused_with_the_file_named(tiny_run, tmp_path, capsys, argv, message):
    argv = [a.format(empty=tmp_path, run=tiny_run) for a in argv]
    assert main(argv + ["--quiet"]) == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("command, words", [
    ("test1", ["225 trials", "penultimate", "FAILED trials", "--top", "--suite-seed", "2013"]),
    ("test2", ["RUN_DIR:GEN", "2250 trials", "--roads", "--suite-seed"]),
    ("report", ["50 %", "--test1"]),
])
def test_help(capsys, command, words):
    with pytest.raises(SystemExit) as e:
        main([command, "--help"])
    assert e.value.code == 0
    text = capsys.readouterr().out
    assert all(w in text for w in words)
