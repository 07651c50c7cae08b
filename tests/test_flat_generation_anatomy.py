"""experiments/flat_generation_anatomy.py on a tiny run whose records are then hand-set."""

import csv
from pathlib import Path

import numpy as np

import roadevo
from roadevo.controller import ctrnn
from roadevo.evolution.rundir import BEST_GENOMES_FILE, GENERATIONS_FILE

from helpers import load_experiment, straight_driver_genome

ROOT = Path(__file__).resolve().parents[1]


def test_sampled_generations_keep_both_ends():
    script = load_experiment("flat_generation_anatomy")
    assert script.sampled_generations([3, 4, 5], 10) == [3, 4, 5]
    assert script.sampled_generations(list(range(100, 201)), 3) == [100, 150, 200]


def test_flat_stretches_are_runs_of_consecutive_flat_generations():
    script = load_experiment("flat_generation_anatomy")
    assert script.flat_stretches([0.1, 0.2, 3.0, 0.0, 5.0, 0.4, 0.4, 0.4]) == [2, 1, 3]
    assert script.flat_stretches([1.0, 2.0]) == []


def test_trial_anatomy_of_a_hand_made_trace():
    script = load_experiment("flat_generation_anatomy")
    trace = np.zeros((4, len(roadevo.TRACE_COLUMNS)))
    col = {name: i for i, name in enumerate(roadevo.TRACE_COLUMNS)}
    trace[:, col["s_left"]] = [300.0, 300.0, 300.0, 120.0]
    trace[:, col["s_right"]] = 300.0
    trace[:, col["heading"]] = np.radians([0.0, 0.0, 0.0, 10.0])
    trace[:, col["alpha"]] = [0.2, 0.2, 0.4, 0.4]
    out = script.trial_anatomy(trace, top_speed=300.0)
    assert out["steps"] == 4 and out["full_speed_share"] == 0.75
    assert np.isclose(out["mean_speed_of_top"], (1 + 1 + 1 + 0.7) / 4)
    assert np.isclose(out["heading_range_deg"], 10.0) and np.isclose(out["mix_std_max"], 0.1)


def tiny_run(tmp_path: Path) -> tuple[Path, roadevo.ExperimentConfig]:
    cfg = roadevo.resolve_config(ROOT / "experiments" / "readings" / "lab.toml", generations=3,
                                 ga={"population": 6, "elites": 1, "parents": 3},
                                 environments={"roads_per_generation": 1, "scenes": [1, 3], "tiles": 8},
                                 trial={"max_steps": 30})
    run = tmp_path / "run"
    roadevo.evolve(cfg, run)
    return run, cfg


def set_records(run: Path, std_by_generation: dict[int, float], genomes: np.ndarray) -> None:
    """Hand-set the standard deviation of some generations and every generation's best genome."""
    with open(run / GENERATIONS_FILE, newline="") as f:
        rows = list(csv.DictReader(f))
    for row in rows:
        row["std_fitness"] = str(std_by_generation.get(int(row["generation"]), 50.0))
    with open(run / GENERATIONS_FILE, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    np.save(run / BEST_GENOMES_FILE, genomes)


def test_a_saturated_straight_driver_is_seen_at_full_speed_and_a_still_one_is_not(tmp_path):
    script = load_experiment("flat_generation_anatomy")
    run, cfg = tiny_run(tmp_path)
    saturated = straight_driver_genome()
    saturated[ctrnn.BIAS_HIDDEN] = 1.0
    saturated[ctrnn.GAIN] = 1.0  # the lab's gain 13: the motor neurons saturate to the last bit
    still = np.full(ctrnn.N_GENES, 0.5)  # every weight and bias 0: both motors at rest
    set_records(run, {1: 0.0, 2: 0.1}, np.stack([still, saturated, still]))

    summary, trials = script.examine_run(run, per_run=10, last=False)
    assert summary["flat_generations"] == 2 and summary["first_flat"] == 1
    assert (summary["flat_stretches"], summary["longest_flat_stretch"], summary["restarts"]) == (1, 2, 0)
    assert [t["generation"] for t in trials] == [1, 1, 2, 2]  # two environments per generation
    assert [t["scene"] for t in trials[:2]] == ["scene1", "scene3"]
    by_generation = {g: [t for t in trials if t["generation"] == g] for g in (1, 2)}
    assert all(t["full_speed_share"] == 1.0 and t["heading_range_deg"] == 0.0 for t in by_generation[1])
    assert all(t["full_speed_share"] == 0.0 for t in by_generation[2])
    assert summary["trials_all_at_full_speed"] == 2
    # the replays are the generation's own trials: the same fitness as evaluating on its environments
    envs = roadevo.draw_environments(cfg, 1)
    expected = roadevo.evaluate(saturated[None], envs, config=cfg).fitness[0]
    assert np.allclose([t["fitness"] for t in by_generation[1]], expected)

    last, rows = script.examine_run(run, per_run=10, last=True)
    assert last["examined_generations"] == 1 and {t["generation"] for t in rows} == {2}


def test_main_writes_the_tables(tmp_path, capsys):
    script = load_experiment("flat_generation_anatomy")
    run, _ = tiny_run(tmp_path)
    set_records(run, {}, roadevo.load_best_genomes(run))
    assert script.main([str(run), "--out", str(tmp_path / "out")]) == 0
    rows = list(csv.DictReader(open(tmp_path / "out" / "runs.csv")))
    assert rows[0]["flat_generations"] == "0" and rows[0]["trials"] == "0"
    assert "| run |" in capsys.readouterr().out


def test_trapped_runs_against_the_others():
    script = load_experiment("flat_generation_anatomy")
    runs = [{"flat_generations": 150, "escaped": 0}, {"flat_generations": 400, "escaped": 0},
            {"flat_generations": 0, "escaped": 1}, {"flat_generations": 3, "escaped": 1}, {"flat_generations": 99, "escaped": 0}]
    line = script.trapped_summary(runs, trapped=100)
    # 0 of 2 against 2 of 3: the exact two-sided p of that 2 x 2 table is 0.4
    assert "flat generations: 2, of which 0 escaped" in line and "the other 3: 2 escaped" in line and "p = 0.4)" in line
    none_trapped = script.trapped_summary([r for r in runs if r["flat_generations"] < 100], trapped=100)
    assert "flat generations: 0, of which 0 escaped" in none_trapped and "no test: one group is empty" in none_trapped
