"""experiments/compare_screen_variants.py on hand-made runs.csv files."""

import csv
import json
from pathlib import Path

import pytest

from helpers import load_experiment, write_runs_csv

from roadevo.campaigns.runs_csv import read_runs_csv

COLUMNS = ("variant", "seed", "escaped", "follower", "test1_success_pct", "solves_all_scenes")


def write_runs(path: Path, rows: list[tuple]) -> Path:
    return write_runs_csv(path, [dict(zip(COLUMNS, row)) for row in rows])


def rows_of(path: Path, rows: list[dict]) -> list:
    """``rows`` as a runs.csv reader sees them."""
    return read_runs_csv(write_runs_csv(path, rows))


def test_variants_against_the_baseline(tmp_path, capsys):
    script = load_experiment("compare_screen_variants")
    a = write_runs(tmp_path / "a.csv", [("lab", 1, 0, 0, 1.0, 0), ("lab", 2, 1, 0, 2.0, 0), ("lab", 3, 1, 1, 3.0, 0)])
    b = write_runs(tmp_path / "b.csv", [("wide", 1, 1, 1, 10.0, 0), ("wide", 2, 1, 1, 60.0, 1), ("wide", 3, 1, 1, 20.0, 0)])
    assert script.main([str(a), str(b), "--out", str(tmp_path / "out")]) == 0
    rows = {r["variant"]: r for r in csv.DictReader(open(tmp_path / "out" / "variants.csv"))}
    wide = rows["wide"]
    assert (wide["escaped"], wide["followers"], wide["solved"], wide["tested"]) == ("3", "3", "1", "3")
    assert float(wide["test1_median"]) == 20.0 and float(wide["test1_max"]) == 60.0
    # every wide run beats every lab run: U/n1n2 = 1, exact two-sided p = 2 / C(6, 3) = 0.1
    assert float(wide["test1_u"]) == 1.0 and float(wide["test1_p"]) == pytest.approx(0.1)
    assert rows["lab"]["test1_p"] == ""
    assert "| wide | 3 | 3 of 3 (p = 1.00) |" in capsys.readouterr().out
    assert (tmp_path / "out" / "variants.png").stat().st_size > 0


def test_a_variant_in_two_files_or_a_missing_baseline_is_refused(tmp_path):
    script = load_experiment("compare_screen_variants")
    a = write_runs(tmp_path / "a.csv", [("lab", 1, 0, 0, 1.0, 0)])
    b = write_runs(tmp_path / "b.csv", [("lab", 2, 0, 0, 1.0, 0)])
    with pytest.raises(SystemExit, match="variant 'lab' is also in .*or --pool"):
        script.main([str(a), str(b), "--out", str(tmp_path / "out")])
    with pytest.raises(SystemExit, match="no runs of the baseline variant 'grey'"):
        script.main([str(a), "--baseline", "grey", "--out", str(tmp_path / "out")])


def test_pool_joins_a_variant_of_two_files_and_refuses_a_seed_given_twice(tmp_path):
    script = load_experiment("compare_screen_variants")
    a = write_runs(tmp_path / "a.csv", [("lab", 1, 0, 0, 1.0, 0), ("lab", 2, 1, 1, 60.0, 1)])
    b = write_runs(tmp_path / "b.csv", [("lab", 3, 1, 1, 70.0, 1)])
    assert script.main([str(a), str(b), "--pool", "--out", str(tmp_path / "out")]) == 0
    lab = next(csv.DictReader(open(tmp_path / "out" / "variants.csv")))
    assert (lab["runs"], lab["solved"], lab["seeds"]) == ("3", "2", "1 2 3")
    again = write_runs(tmp_path / "again.csv", [("lab", 2, 0, 0, 5.0, 0)])
    with pytest.raises(SystemExit, match="again.csv: the run of variant 'lab' with seed 2 is also in .*a.csv"):
        script.main([str(a), str(again), "--pool", "--out", str(tmp_path / "out")])


def test_seeds_keep_a_subset_of_the_runs(tmp_path, capsys):
    script = load_experiment("compare_screen_variants")
    a = write_runs(tmp_path / "a.csv", [("lab", s, 1, 0, float(s), 0) for s in (1, 2, 3, 7)]
                   + [("long", s, 1, 1, 50.0 + s, 1) for s in (1, 2, 3, 7)])
    assert script.main([str(a), "--seeds", "1-2,7", "--out", str(tmp_path / "out")]) == 0
    rows = {r["variant"]: r for r in csv.DictReader(open(tmp_path / "out" / "variants.csv"))}
    assert rows["lab"]["seeds"] == "1 2 7" and rows["long"]["seeds"] == "1 2 7"
    assert float(rows["long"]["test1_median"]) == 52.0
    pairs = next(csv.DictReader(open(tmp_path / "out" / "paired.csv")))
    assert (pairs["pairs"], pairs["only_variant_solves"], pairs["test1_higher"]) == ("3", "3", "3")
    assert script.parse_seeds("201-203, 210") == {201, 202, 203, 210}
    for bad, message in [("20a", "'20a' is not a seed"), ("210-201", "'210-201': the range ends before it starts")]:
        with pytest.raises(SystemExit):
            script.main([str(a), "--seeds", bad, "--out", str(tmp_path / "out")])
        assert message in capsys.readouterr().err


def test_flat_generations_count_the_generations_whose_population_scores_alike(tmp_path):
    script = load_experiment("compare_screen_variants")
    run = tmp_path / "run"
    run.mkdir()
    (run / "generations.csv").write_text("generation,std_fitness\n0,31.5\n1,0.49\n2,0.0\n3,0.5\n")
    with_run, without = rows_of(tmp_path / "runs.csv", [{"seed": 1, "run_dir": "run"}, {"seed": 2, "run_dir": ""}])
    assert script.flat_generations(with_run) == 2
    assert script.flat_generations(without) is None


def test_road_types_average_each_runs_best_agent(tmp_path):
    script = load_experiment("compare_screen_variants")

    def run(name: str, best: str, bend40: float, straight: float):
        d = tmp_path / name / "test1"
        d.mkdir(parents=True)
        (d / "figure4.csv").write_text(
            "agent,factor,category,trials,successes,success_pct\n"
            f"{best},scene,scene 1,75,0,0\n{best},road,bend 40°,6,0,{bend40}\n{best},road,straight,15,0,{straight}\n"
            "other,road,bend 40°,6,6,100\n")  # another agent of the run's Table 2: not the run's best
        (row,) = rows_of(tmp_path / f"{name}.csv", [{"seed": 1, "run_dir": name, "test1_agent": best,
                                                      "test1_success_pct": 1.0, "solves_all_scenes": 0}])
        return row

    (untested,) = rows_of(tmp_path / "untested.csv", [{"seed": 1, "run_dir": ""}])
    variants = {"lab": [run("a", "1-5", 0.0, 20.0), run("b", "2-9", 10.0, 40.0), untested],
                "sharp": [run("c", "3-1", 50.0, 60.0)]}
    rows = script.road_type_success(variants)
    got = {(r["variant"], r["category"]): (r["runs"], r["mean_success_pct"]) for r in rows}
    assert got == {("lab", "bend 40°"): (2, 5.0), ("lab", "straight"): (2, 30.0),
                   ("sharp", "bend 40°"): (1, 50.0), ("sharp", "straight"): (1, 60.0)}
    table = script.road_type_markdown(rows)
    assert "| variant | runs | bend 40° | straight |" in table and "| lab | 2 | 5.0 | 30.0 |" in table


def test_evolution_hours_a_run_and_per_solving_run(tmp_path):
    script = load_experiment("compare_screen_variants")

    def run(seed: int, seconds: list[float], solved: int) -> dict:
        d = tmp_path / f"seed-{seed}"
        d.mkdir()
        (d / "generations.csv").write_text("generation,std_fitness,seconds\n" +
                                           "".join(f"{g},10.0,{s}\n" for g, s in enumerate(seconds)))
        return {"variant": "v", "seed": seed, "run_dir": d.name, "escaped": 1, "follower": 1,
                "test1_success_pct": 60, "solves_all_scenes": solved, "best_fitness": 900}

    made = [run(1, [1800.0, 1800.0], 1), run(2, [3600.0, 3600.0], 0), run(3, [1800.0, 5400.0], 0)]
    rows = rows_of(tmp_path / "runs.csv", made)
    assert script.evolution_hours(rows[0]) == 1.0
    got = {r["variant"]: r for r in script.compare({"v": rows}, "v")}["v"]
    # the median run took 2 h; the three runs' 5 h bought one solving run
    assert got["evolution_hours_median"] == 2.0 and got["evolution_hours_per_solving_run"] == 5.0
    unsolved = script.compare({"v": rows_of(tmp_path / "unsolved.csv", [r | {"solves_all_scenes": 0} for r in made])}, "v")[0]
    assert unsolved["evolution_hours_per_solving_run"] != unsolved["evolution_hours_per_solving_run"]  # NaN: none solved
    assert "| 2.00, 5.00 | — |" in script.markdown([got], "v")  # no Test I or II recorded


def test_test_hours_add_test_i_and_ii_as_recorded(tmp_path):
    script = load_experiment("compare_screen_variants")

    def run(name: str, seconds: dict[str, float | None]):
        for test, s in seconds.items():
            (tmp_path / name / test).mkdir(parents=True)
            (tmp_path / name / test / "postevaluation.json").write_text(json.dumps({"test": test} | ({} if s is None else {"seconds": s})))
        (row,) = rows_of(tmp_path / f"{name}.csv", [{"seed": 1, "run_dir": name}])
        return row

    assert script.test_hours(run("both", {"test1": 3000.0, "test2": 600.0})) == 1.0
    assert script.test_hours(run("old", {"test1": None, "test2": 600.0})) is None  # made before seconds were recorded
    assert script.test_hours(run("untested", {"test1": 60.0})) is None
    assert script.test_hours(rows_of(tmp_path / "none.csv", [{"seed": 1, "run_dir": ""}])[0]) is None


def test_p_values_too_small_for_their_digits_are_written_in_full():
    script = load_experiment("compare_screen_variants")
    row = {"variant": "v", "runs": 10, "escaped": 9, "followers": 8, "tested": 10, "solved": 7, "solved_lo": 40.0,
           "solved_hi": 90.0, "test1_median": 70.0, "test1_max": 75.0, "flat_generations_median": 0,
           "evolution_hours_median": 0.5, "evolution_hours_per_solving_run": 0.7, "test_hours_median": 0.1,
           "escaped_p": 0.0004, "followers_p": 0.05, "test1_u": 0.99, "test1_p": 0.0123}
    line = script.markdown([row], "lab").splitlines()[-1]
    assert "9 of 10 (p = 4.0e-04)" in line and "8 of 10 (p = 0.05)" in line and "0.99, p = 0.012" in line


def test_the_same_success_written_with_other_digits_is_a_tie(tmp_path):
    script = load_experiment("compare_screen_variants")
    a = rows_of(tmp_path / "a.csv", [{"variant": "lab", "seed": 1, "escaped": 0, "follower": 0, "solves_all_scenes": 0,
                                      "test1_success_pct": "1.3333333333333335"}])
    b = rows_of(tmp_path / "b.csv", [{"variant": "v", "seed": 1, "escaped": 0, "follower": 0, "solves_all_scenes": 0,
                                      "test1_success_pct": "1.33333"}])
    got = {r["variant"]: r for r in script.compare({"lab": a, "v": b}, "lab")}["v"]
    assert got["test1_u"] == 0.5  # a tie, not a win by 3e-6


def test_variants_with_the_baselines_seeds_are_compared_pair_by_pair(tmp_path, capsys):
    script = load_experiment("compare_screen_variants")
    a = write_runs(tmp_path / "a.csv", [("base", 1, 1, 1, 50.0, 1), ("base", 2, 1, 1, 30.0, 0), ("base", 3, 1, 0, 5.0, 0),
                                        ("base", 4, 0, 0, 1.0, 0)])
    # seed 5 has no baseline twin; seed 1 solves in both, 2 and 3 only in the variant, 4 in neither
    b = write_runs(tmp_path / "b.csv", [("late", 1, 1, 1, 40.0, 1), ("late", 2, 1, 1, 60.0, 1), ("late", 3, 1, 1, 55.0, 1),
                                        ("late", 4, 0, 0, 1.0, 0), ("late", 5, 1, 1, 70.0, 1)])
    assert script.main([str(a), str(b), "--baseline", "base", "--out", str(tmp_path / "out")]) == 0
    (row,) = list(csv.DictReader(open(tmp_path / "out" / "paired.csv")))
    assert (row["pairs"], row["both_solve"], row["only_variant_solves"], row["only_baseline_solves"], row["neither_solves"]) \
        == ("4", "1", "2", "0", "1")
    assert float(row["solves_p"]) == pytest.approx(0.5)  # 2 discordant pairs one way: 2 * (1/2)^2
    assert (row["test1_higher"], row["test1_lower"], row["test1_ties"]) == ("2", "1", "1")
    assert float(row["test1_difference_median"]) == pytest.approx(15.0)  # differences -10, 30, 50, 0
    assert "| late | base | 4 | 1, 2, 0, 1 (p = 0.500) | 2, 1, 1 (p = 1.000) | +15.0 |" in capsys.readouterr().out


def test_no_paired_table_without_shared_seeds(tmp_path):
    script = load_experiment("compare_screen_variants")
    a = write_runs(tmp_path / "a.csv", [("lab", 1, 0, 0, 1.0, 0)])
    b = write_runs(tmp_path / "b.csv", [("wide", 2, 1, 1, 10.0, 0)])
    assert script.main([str(a), str(b), "--out", str(tmp_path / "out")]) == 0
    assert not (tmp_path / "out" / "paired.md").exists()


def test_run_folders_are_read_from_the_folder_of_their_runs_csv(tmp_path, monkeypatch):
    """runs.csv names its runs relative to its own folder: the flat generations of a run are
    found whatever the working directory."""
    script = load_experiment("compare_screen_variants")
    run = tmp_path / "campaign" / "lab" / "seed-1"
    run.mkdir(parents=True)
    (run / "generations.csv").write_text(
        "generation,best_fitness,mean_fitness,std_fitness,seconds\n0,1,1,0.0,1\n1,2,1,5.0,1\n")
    table = tmp_path / "campaign" / "so-far" / "runs.csv"
    table.parent.mkdir()
    write_runs_csv(table, [{"variant": "lab", "seed": 1, "run_dir": "../lab/seed-1"}, {"variant": "lab", "seed": 2, "run_dir": ""}])
    monkeypatch.chdir(tmp_path)
    one, none = script.read_runs([table])["lab"]
    assert one.run_dir.resolve() == run.resolve() and none.run_dir is None
    assert script.flat_generations(one) == 1 and script.flat_generations(none) is None
