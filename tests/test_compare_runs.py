"""experiments/compare_runs.py on hand-made records."""

import csv

from helpers import load_experiment

COLUMNS = ["generation", "best_fitness", "mean_fitness", "best_index", "seconds"]


def write_run(path, rows):
    path.mkdir()
    with open(path / "generations.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(COLUMNS)
        writer.writerows(rows)
    return path


def test_relative_differences_tell_rounding_from_another_course():
    script = load_experiment("compare_runs")
    as_dicts = lambda rows: [dict(zip(COLUMNS, map(str, r))) for r in rows]  # noqa: E731
    recorded = as_dicts([[0, 100.0, 0.5, 3, 1.0], [1, 200.0, 0.25, 4, 1.0], [2, 300.0, 10.0, 7, 1.0]])
    rounded = as_dicts([[0, 100.0 + 1e-9, 0.5, 3, 9.0], [1, 200.0, 0.25 + 1e-12, 4, 9.0], [2, 300.0, 10.0, 7, 9.0]])
    other = as_dicts([[0, 100.0, 0.5, 3, 1.0], [1, 200.0, 0.25, 9, 1.0], [2, 303.0, 10.0, 1, 1.0]])
    largest, beyond = script.relative_differences(rounded, recorded, 1e-6)
    assert beyond is None and 1e-12 <= largest <= 1.1e-11  # 1e-9 / 100; the seconds do not count
    largest, beyond = script.relative_differences(other, recorded, 1e-6)
    assert beyond == 2 and abs(largest - 0.01) < 1e-12  # best_index 4 -> 9 is no statistic
    assert script.relative_differences(other[:2], recorded, 1e-6) == (0.0, None)  # only the generations both have


def test_main_compares_the_common_generations_without_genomes(tmp_path, capsys):
    script = load_experiment("compare_runs")
    longer = write_run(tmp_path / "longer", [[0, 100.0, 0.5, 3, 1.0], [1, 210.0, 0.25, 4, 1.0], [2, 5.0, 1.0, 0, 1.0]])
    recorded = write_run(tmp_path / "recorded", [[0, 100.0, 0.5, 3, 1.0], [1, 200.0, 0.25, 4, 1.0]])
    assert script.main([str(longer), str(recorded), "--rtol", "1e-3"]) == 1
    out = capsys.readouterr().out
    assert "generations: 3 vs 2" in out and "differ from generation 1" in out
    assert "first beyond 0.001 at generation 1" in out and "largest relative difference 5.0e-02" in out
    assert "best genomes: not compared" in out


def test_main_accepts_identical_runs(tmp_path, capsys):
    import numpy as np

    script = load_experiment("compare_runs")
    rows = [[0, 100.0, 0.5, 3, 1.0], [1, 200.0, 0.25, 4, 2.0]]
    runs = [write_run(tmp_path / name, rows) for name in ("a", "b")]
    for run in runs:
        np.save(run / "best_genomes.npy", np.arange(6.0).reshape(2, 3))
    assert script.main([str(runs[0]), str(runs[1])]) == 0
    out = capsys.readouterr().out
    assert "statistics: identical" in out and "best genomes: identical" in out
    np.save(runs[1] / "best_genomes.npy", np.arange(6.0).reshape(2, 3) + 1)
    assert script.main([str(runs[0]), str(runs[1])]) == 1
