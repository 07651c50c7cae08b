"""Does the fast sensor's preset change Test I? Two `roadevo test1` outputs of the same agents,
each evaluated with another `--sensor-preset`, compared agent by agent and trial by trial.

    python experiments/compare_presets.py A/test1.csv B/test1.csv [--names standard precise]

Prints, per agent, the success in % under each (overall and by scene), the largest difference
in percentage points, the trials whose outcome changed, and whether any run's solving of all
three scenes (roadevo.evaluation.outcomes.solves_all_scenes) or its best agent changes.
"""

from __future__ import annotations

import argparse
import csv
import statistics
from collections import defaultdict
from pathlib import Path

from roadevo.evaluation.outcomes import sign_test, solves_all_scenes

def read_outcomes(path: Path) -> dict[tuple[str, int], tuple[int, int]]:
    """(agent, trial) -> (scene, success) of a test1.csv."""
    try:
        with open(path, newline="") as f:
            return {(r["agent"], int(r["trial"])): (int(r["scene"]), int(r["success"])) for r in csv.DictReader(f)}
    except (OSError, KeyError, ValueError) as e:
        raise SystemExit(f"{path}: not a test1.csv of `roadevo test1` ({e})") from None


def success_by_agent(outcomes) -> dict[str, dict]:
    per = defaultdict(lambda: {"all": [0, 0], 1: [0, 0], 2: [0, 0], 3: [0, 0]})
    for (agent, _), (scene, success) in outcomes.items():
        for key in ("all", scene):
            per[agent][key][0] += success
            per[agent][key][1] += 1
    return {a: {k: 100.0 * s / n for k, (s, n) in d.items()} for a, d in per.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("a", type=Path, help="test1.csv of the first preset")
    ap.add_argument("b", type=Path, help="test1.csv of the second preset")
    ap.add_argument("--names", nargs=2, default=("A", "B"), metavar=("A", "B"), help="labels of the two")
    args = ap.parse_args(argv)
    a, b = read_outcomes(args.a), read_outcomes(args.b)
    if a.keys() != b.keys():
        raise SystemExit(f"{args.a} and {args.b} hold different agents or trials: compare outputs of the same agents")
    sa, sb = success_by_agent(a), success_by_agent(b)
    changed = sum(a[k][1] != b[k][1] for k in a)
    print(f"{len(sa)} agents, {len(a)} trials; outcome changed in {changed} ({100 * changed / len(a):.2f} %)")
    name_a, name_b = args.names
    print(f"| agent | {name_a} | {name_b} | difference (points) |")
    print("| --- | ---: | ---: | ---: |")
    diffs = []
    for agent in sorted(sa, key=lambda x: (int(x.split("-")[0]), int(x.split("-")[1]))):
        d = sb[agent]["all"] - sa[agent]["all"]
        diffs.append(abs(d))
        print(f"| {agent} | {sa[agent]['all']:.1f} | {sb[agent]['all']:.1f} | {d:+.1f} |")
    signed = [sb[x]["all"] - sa[x]["all"] for x in sa]
    higher, lower = sum(d > 0 for d in signed), sum(d < 0 for d in signed)
    print(f"{name_b} higher for {higher} agents, lower for {lower}, the same for {len(signed) - higher - lower} "
          f"(sign test p = {sign_test(higher, lower):.2f}); mean difference {statistics.mean(signed):+.2f} points, "
          f"median |difference| {statistics.median(diffs):.2f}, largest {max(diffs):.2f}")
    runs = sorted({agent.split("-")[0] for agent in sa}, key=int)
    solving = {name_a: 0, name_b: 0}
    best_moves = []
    for run in runs:
        agents = [x for x in sa if x.split("-")[0] == run]
        best = {}
        for label, s in ((name_a, sa), (name_b, sb)):
            top = max(agents, key=lambda x: (s[x]["all"], x))
            solved = any(solves_all_scenes({k: s[x][k] for k in (1, 2, 3)}) for x in agents)
            solving[label] += solved
            best[label] = (top, s[top]["all"], solved)
        best_moves.append(abs(best[name_b][1] - best[name_a][1]))
        if best[name_a][2] != best[name_b][2] or best[name_a][0] != best[name_b][0]:
            print(f"run {run}: {name_a} best {best[name_a][0]} {best[name_a][1]:.1f} % (solves: {best[name_a][2]}), "
                  f"{name_b} best {best[name_b][0]} {best[name_b][1]:.1f} % (solves: {best[name_b][2]})")
    print(f"largest change of a run's best agent's success: {max(best_moves):.2f} points")
    print("runs solving all three scenes among these agents: "
          + ", ".join(f"{label} {n} of {len(runs)}" for label, n in solving.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
