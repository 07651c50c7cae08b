"""The counts behind results.md's campaign sections: which runs miss the solving rule in one
scene only (and in which scene) and whether they perceive colour dynamically, how many fixed
mixes fail two scenes or more, whether one scene is the hardest (each pair of scenes, run by
run, a sign test on which the best Test I agent does better in), a seed range's median best
Test I, and each run's core-minutes and Test I / II seconds.

    python experiments/near_misses.py SUMMARY_DIR PERCEPTION_DIR --variant high-contrast \\
        [--from-seed 211] [--runs RUN_DIR ...]

SUMMARY_DIR is an `experiments/summarise_test1.py` output (runs.csv), PERCEPTION_DIR an
`experiments/colour_perception.py` output (perception.csv) of the same runs; --runs are the
run directories whose times are summed (the `seconds` of generations.csv and of the tests'
postevaluation.json).
"""

from __future__ import annotations

import argparse
import csv
import json
import statistics
from pathlib import Path

from roadevo.campaigns.runs_csv import RUNS_CSV, SCENE_COLUMNS, read_runs_csv
from roadevo.errors import RunsCsvError
from roadevo.evaluation.outcomes import SOLVED_PCT, sign_test
from roadevo.evaluation.perception import NOISE_WEIGHT_LIMIT


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("summary", type=Path)
    ap.add_argument("perception", type=Path)
    ap.add_argument("--variant", required=True, help="the runs.csv variant (group) to count")
    ap.add_argument("--from-seed", type=int, default=0, help="seeds from this one on for the median (default: all)")
    ap.add_argument("--runs", nargs="*", type=Path, default=[], help="run directories to time")
    a = ap.parse_args(argv)
    try:
        runs = [r for r in read_runs_csv(a.summary / RUNS_CSV, tested_only=True) if r.variant == a.variant]
    except RunsCsvError as e:
        raise SystemExit(str(e)) from None
    if not runs:
        raise SystemExit(f"{a.summary / RUNS_CSV}: no runs of variant {a.variant!r} with a Test I")
    if any(r.test1_scene_pct is None for r in runs):
        raise SystemExit(f"{a.summary / RUNS_CSV}: expected the columns {', '.join(SCENE_COLUMNS)}")
    dynamic: dict[str, bool] = {}
    for r in csv.DictReader(open(a.perception / "perception.csv")):
        dynamic[r["agent"]] = dynamic.get(r["agent"], True) and float(r["noise_weight"]) <= NOISE_WEIGHT_LIMIT
    pct = {r.seed: list(r.test1_scene_pct.values()) for r in runs}
    missed = {seed: sum(p < SOLVED_PCT for p in scenes) for seed, scenes in pct.items()}
    one = [r for r in runs if missed[r.seed] == 1]
    fixed = [r for r in runs if not dynamic[r.test1_agent]]
    print(f"{len(runs)} runs; one-scene misses {len(one)}, of them dynamic {sum(dynamic[r.test1_agent] for r in one)}")
    print(f"fixed mixes {len(fixed)}, failing two scenes or more {sum(missed[r.seed] >= 2 for r in fixed)}")
    by_scene = [sum(pct[r.seed][s] < SOLVED_PCT for r in one) for s in range(3)]
    print("one-scene misses in scene 1, 2, 3: " + ", ".join(map(str, by_scene)))
    for first, second in ((0, 1), (0, 2), (1, 2)):
        lower = sum(p[first] < p[second] for p in pct.values())
        higher = sum(p[first] > p[second] for p in pct.values())
        print(f"scene {first + 1} below scene {second + 1} in {lower} runs, above in {higher} "
              f"(sign test p = {sign_test(lower, higher):.2f})")
    later = [r.test1_success_pct for r in runs if r.seed >= a.from_seed]
    print(f"median best Test I of seeds >= {a.from_seed}: {statistics.median(later):.1f} % ({len(later)} runs)")
    if a.runs:
        minutes = [sum(float(g["seconds"]) for g in csv.DictReader(open(d / "generations.csv"))) / 60 for d in a.runs]
        tests = {t: [json.loads((d / t / "postevaluation.json").read_text())["seconds"] for d in a.runs] for t in ("test1", "test2")}
        print(f"core-minutes {min(minutes):.0f}-{max(minutes):.0f}; "
              + "; ".join(f"{t} {min(v):.0f}-{max(v):.0f} s" for t, v in tests.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
