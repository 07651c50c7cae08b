"""Two sets of Test II agents side by side: per set, the agents, their median and total texture
pairs followed both ways and one way only, and their median Test II success, each compared
between the sets by the exact Mann-Whitney test (the agents are independent runs, not pairs).

    python experiments/summarise_test2.py docs/results/reversal-neuron/reversal-neuron/seed-*/test2 --out /tmp/reversal-test2
    python experiments/summarise_test2.py docs/results/high-contrast-2000/high-contrast/seed-*/test2 \\
      docs/results/high-contrast-more/high-contrast/seed-*/test2 docs/results/default-more/default/seed-*/test2 \\
      docs/results/default-more-2/default/seed-*/test2 --out /tmp/default-test2
    python experiments/compare_test2.py /tmp/reversal-test2/test2.csv /tmp/default-test2/test2.csv --names reversal default

Each argument is a test2.csv written by experiments/summarise_test2.py (one row per agent).
Exit status 0.
"""

from __future__ import annotations

import argparse
import csv
import statistics
from pathlib import Path

from roadevo.evaluation.outcomes import format_p_value, rank_sum_test

MEASURES = {"pairs_both_ways": "pairs followed both ways", "pairs_one_way_only": "pairs followed one way only",
            "success_pct": "Test II success %"}
"""test2.csv column -> what it is called in the output."""


def read_measures(test2_csv: Path) -> dict[str, list[float]]:
    """Column -> one value per agent, for each column of MEASURES."""
    if not test2_csv.is_file():
        raise SystemExit(f"{test2_csv}: no such file (expected a test2.csv of experiments/summarise_test2.py)")
    with open(test2_csv, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise SystemExit(f"{test2_csv}: no agents")
    missing = [c for c in MEASURES if c not in rows[0]]
    if missing:
        raise SystemExit(f"{test2_csv}: missing column(s) {', '.join(missing)}; "
                         "rerun experiments/summarise_test2.py, which writes them")
    values = {}
    for column in MEASURES:
        try:
            values[column] = [float(r[column]) for r in rows]
        except ValueError:
            raise SystemExit(f"{test2_csv}: column {column!r} must hold numbers") from None
    return values


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("first", type=Path, help="a test2.csv")
    ap.add_argument("second", type=Path, help="another test2.csv")
    ap.add_argument("--names", nargs=2, default=("first", "second"), metavar=("FIRST", "SECOND"),
                    help="what to call the two sets in the output")
    args = ap.parse_args(argv)
    a, b = read_measures(args.first), read_measures(args.second)
    name_a, name_b = args.names
    n_a, n_b = len(a["success_pct"]), len(b["success_pct"])
    print(f"| measure | {name_a} ({n_a} agents): median, total | {name_b} ({n_b} agents): median, total | Mann–Whitney p |")
    print("|---|---|---|---:|")
    for column, title in MEASURES.items():
        x, y = a[column], b[column]
        _, p = rank_sum_test(x, y)
        if column == "success_pct":  # a percentage: its median only, to a tenth
            cells = [f"{statistics.median(v):.1f}" for v in (x, y)]
        else:  # counts of pairs: the median agent's and all agents' together
            cells = [f"{statistics.median(v):g}, {sum(v):g}" for v in (x, y)]
        print(f"| {title} | {cells[0]} | {cells[1]} | {format_p_value(p)} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
