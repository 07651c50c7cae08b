"""Do two campaigns on the same seeds perceive colour dynamically on the same seeds? Pairs the
runs of two perception.csv files (experiments/colour_perception.py) by seed and counts the seeds
dynamic in both, in the first only, in the second only and in neither, with the exact sign
test (McNemar's) on the seeds dynamic in one only.

    A=docs/results/default-more-2/perception B=docs/results/contrast-0.4-2000/perception
    python experiments/paired_perception.py $A/perception.csv $B/perception.csv --names 0.6 0.4

A run's seed is the number before the dash of its agent label ("203-1892", or
"variant/203-1892" where one file holds several variants of a seed). Seeds that only one file
holds are listed and left out of the counts. Exit status 0.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

from roadevo.evaluation.outcomes import format_p_value, sign_test


def dynamic_by_seed(perception_csv: Path) -> dict[int, tuple[str, bool]]:
    """Seed -> (agent label, whether it perceives dynamically), from a perception.csv's rows (one
    per agent and scene, each carrying the agent's ``dynamic`` flag)."""
    if not perception_csv.is_file():
        raise SystemExit(f"{perception_csv}: no such file (expected experiments/colour_perception.py's perception.csv)")
    seeds: dict[int, tuple[str, bool]] = {}
    with open(perception_csv, newline="") as f:
        for line, row in enumerate(csv.DictReader(f), start=2):
            try:
                label, flag = row["agent"], row["dynamic"]
                seed = int(label.rsplit("/", 1)[-1].split("-", 1)[0])
            except (KeyError, ValueError, AttributeError):
                raise SystemExit(f"{perception_csv}, line {line}: expected an 'agent' of the form SEED-GENERATION "
                                 f"and a 'dynamic' of 0 or 1, got {row}") from None
            if flag not in ("0", "1"):
                raise SystemExit(f"{perception_csv}, line {line}: 'dynamic' must be 0 or 1, got {flag!r}")
            if seed in seeds and seeds[seed][0] != label:
                raise SystemExit(f"{perception_csv}: seed {seed} has two agents, {seeds[seed][0]} and {label}; "
                                 "give one campaign's variant per file")
            seeds[seed] = (label, flag == "1")
    return seeds


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("first", type=Path, help="a perception.csv")
    ap.add_argument("second", type=Path, help="a perception.csv of runs on the same seeds")
    ap.add_argument("--names", nargs=2, default=("first", "second"), metavar=("FIRST", "SECOND"),
                    help="what to call the two campaigns in the output")
    args = ap.parse_args(argv)
    a, b = dynamic_by_seed(args.first), dynamic_by_seed(args.second)
    name_a, name_b = args.names
    shared = sorted(set(a) & set(b))
    unpaired = sorted(set(a) ^ set(b))
    if not shared:
        raise SystemExit(f"{args.first} and {args.second} share no seed")
    print(f"| seed | {name_a} | dynamic | {name_b} | dynamic |")
    print("|---:|---|---|---|---|")
    for seed in shared:
        print(f"| {seed} | {a[seed][0]} | {'yes' if a[seed][1] else 'no'} | {b[seed][0]} | {'yes' if b[seed][1] else 'no'} |")
    both = sum(a[s][1] and b[s][1] for s in shared)
    only_a = sum(a[s][1] and not b[s][1] for s in shared)
    only_b = sum(b[s][1] and not a[s][1] for s in shared)
    neither = len(shared) - both - only_a - only_b
    print(f"\n{len(shared)} seeds: dynamic in both {both}, only at {name_a} {only_a}, only at {name_b} {only_b}, "
          f"in neither {neither}; sign test on the {only_a + only_b} discordant seeds "
          f"p = {format_p_value(sign_test(only_a, only_b))}")
    if unpaired:
        print(f"left out, in one file only: seeds {', '.join(map(str, unpaired))}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
