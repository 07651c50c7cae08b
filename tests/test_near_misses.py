"""experiments/near_misses.py: the counts behind results.md's campaign sections."""

import csv

from helpers import load_experiment

near_misses = load_experiment("near_misses")


def _write(path, rows):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def test_counts_one_scene_misses_dynamic_agents_and_fixed_mixes(tmp_path, capsys):
    # seed 1 solves; 2 misses scene 3 only and is dynamic; 3 misses two scenes with a fixed mix;
    # 4 misses one scene with a fixed mix; another variant's run is not counted
    scenes = {1: (60, 55, 70), 2: (60, 55, 40), 3: (10, 0, 70), 4: (0, 80, 70), 5: (0, 0, 0)}
    _write(tmp_path / "runs.csv", [
        {"variant": "v" if seed < 5 else "other", "seed": seed, "test1_agent": f"{seed}-9", "test1_success_pct": 10 * seed,
         "solves_all_scenes": int(seed == 1), **{f"test1_scene{s}_pct": pct for s, pct in zip((1, 2, 3), scenes[seed])}}
        for seed in scenes])
    noise = {1: (0.0, 0.1, 0.2), 2: (0.1, 0.0, 0.05), 3: (0.9, 0.0, 0.0), 4: (0.0, 0.3, 0.0), 5: (0, 0, 0)}
    _write(tmp_path / "perception.csv", [{"agent": f"{seed}-9", "scene": s, "noise_weight": w}
                                         for seed, ws in noise.items() for s, w in zip((1, 2, 3), ws)])
    assert near_misses.main([str(tmp_path), str(tmp_path), "--variant", "v", "--from-seed", "3"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "4 runs; one-scene misses 2, of them dynamic 1"
    assert out[1] == "fixed mixes 2, failing two scenes or more 1"
    assert out[2] == "one-scene misses in scene 1, 2, 3: 1, 0, 1"
    # scene 1 against 2: 60 > 55, 60 > 55, 10 > 0, 0 < 80; 1 against 3: 60 < 70, 60 > 40, 10 < 70,
    # 0 < 70; 2 against 3: 55 < 70, 55 > 40, 0 < 70, 80 > 70 (the other variant's run left out)
    assert out[3] == "scene 1 below scene 2 in 1 runs, above in 3 (sign test p = 0.62)"
    assert out[4] == "scene 1 below scene 3 in 3 runs, above in 1 (sign test p = 0.62)"
    assert out[5] == "scene 2 below scene 3 in 2 runs, above in 2 (sign test p = 1.00)"
    assert out[6] == "median best Test I of seeds >= 3: 35.0 % (2 runs)"
