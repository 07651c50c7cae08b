"""Does the fast sensor's preset change Test I? Two `roadevo test1` outputs of the same agents,
each evaluated with another `--sensor-preset`, compared agent by agent and trial by trial.

    python experiments/compare_presets.py A/test1.csv B/test1.csv [--names standard precise]

Prints, per agent, the success in % under each (overall and by scene), the largest difference
in percentage points, the trials whose outcome changed, and whether any run's solving of all
three scenes (>= 50 % of each scene's 75 trials) or its best agent changes.
"""

from __future__ import annotations

import argparse
import csv
from collections import defaultdict
from pathlib import Path

SOLVE_FRACTION = 0.5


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
    same = sum(x == 0 for x in diffs)
    print(f"largest difference {max(diffs):.2f} points; {same} of {len(diffs)} agents score the same; "
          f"median |difference| {sorted(diffs)[len(diffs) // 2]:.2f}")
    runs = sorted({agent.split("-")[0] for agent in sa}, key=int)
    for run in runs:
        agents = [x for x in sa if x.split("-")[0] == run]
        best = {}
        for label, s in ((name_a, sa), (name_b, sb)):
            top = max(agents, key=lambda x: (s[x]["all"], x))
            solved = any(all(s[x][k] >= 100 * SOLVE_FRACTION for k in (1, 2, 3)) for x in agents)
            best[label] = (top, s[top]["all"], solved)
        if best[name_a][2] != best[name_b][2] or best[name_a][0] != best[name_b][0]:
            print(f"run {run}: {name_a} best {best[name_a][0]} {best[name_a][1]:.1f} % (solves: {best[name_a][2]}), "
                  f"{name_b} best {best[name_b][0]} {best[name_b][1]:.1f} % (solves: {best[name_b][2]})")
    a_solve = sum(any(all(sa[x][k] >= 50 for k in (1, 2, 3)) for x in sa if x.split("-")[0] == r) for r in runs)
    b_solve = sum(any(all(sb[x][k] >= 50 for k in (1, 2, 3)) for x in sb if x.split("-")[0] == r) for r in runs)
    print(f"runs solving all three scenes among these agents: {name_a} {a_solve} of {len(runs)}, {name_b} {b_solve} of {len(runs)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
