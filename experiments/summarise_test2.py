"""Test II of one or more agents in a few numbers (issue 10, item 3): per agent, its success
over all trials, how many of the 15 texture pairs it solves (the mean of a pair's two orderings
at least 0.5), how many it follows both ways and how many one way only (each ordering's own
success at least 0.5: the paper's "not able to follow both reversals of road and ground
textures"), its best pairs, and the pair the paper names as unsolvable (sand / asphalt 2).

    python experiments/summarise_test2.py docs/results/sharp-roads-2000/*/seed-*/test2 --out DIR

Each argument is a Test II output directory (``roadevo test2 --out``, or a campaign run's
``test2/`` post-step); its ``figure6.csv`` is read. Writes DIR/test2.md, DIR/test2.csv and DIR/figure6-AGENT.png, the paper's
Figure 6 of the agent with the highest Test II success (the first such, on a tie).
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

from roadevo.analysis.figures import figure6
from roadevo.analysis.postevaluation_files import FIGURE6_CSV
from roadevo.analysis.tables import test2_success_pct

SOLVED = 0.5
"""A pair is solved when the mean of its two orderings' success is at least this."""
UNSOLVABLE = frozenset({"sand", "asphalt2"})
"""The pair the paper names as one no agent solves."""


def agent_summaries(figure6_csv: Path) -> list[dict]:
    """One summary per agent of a figure6.csv (every ordered pair has the same trials, so the
    mean of the pairs' mean success is the success over all trials)."""
    with open(figure6_csv, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise SystemExit(f"{figure6_csv}: no rows")
    by_agent: dict[str, list[dict]] = {}
    for r in rows:
        by_agent.setdefault(r["agent"], []).append(r)
    success = test2_success_pct(rows)
    out = []
    for agent, pairs in by_agent.items():
        share = [float(r["mean_success"]) for r in pairs]
        best = sorted(pairs, key=lambda r: -float(r["mean_success"]))[:3]
        hard = [r for r in pairs if {r["texture_a"], r["texture_b"]} == UNSOLVABLE]
        ways = [(float(r["a_on_b_success_pct"]) >= 100 * SOLVED) + (float(r["b_on_a_success_pct"]) >= 100 * SOLVED) for r in pairs]
        out.append({"agent": agent, "source": str(figure6_csv.parent), "pairs": len(pairs),
                    "success_pct": success[agent], "pairs_solved": sum(s >= SOLVED for s in share),
                    "pairs_both_ways": ways.count(2), "pairs_one_way_only": ways.count(1),
                    "best_pairs": "; ".join(f"{r['texture_a']}/{r['texture_b']} {100 * float(r['mean_success']):.0f} %" for r in best),
                    "sand_asphalt2_pct": "" if not hard else
                    f"{float(hard[0]['a_on_b_success_pct']):.0f} / {float(hard[0]['b_on_a_success_pct']):.0f}"})
    return out


def figure6_rows(figure6_csv: Path, agent: str) -> list[dict]:
    """One agent's rows of a figure6.csv, with the bar portions as numbers, for the figure."""
    with open(figure6_csv, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["agent"] == agent]
    return [{**r, "dark_portion": float(r["dark_portion"]), "light_portion": float(r["light_portion"])} for r in rows]


def markdown(rows: list[dict]) -> str:
    lines = ["| agent | Test II success % | pairs solved (of 15) | both ways | one way only | best pairs (mean of both orderings) | "
             "sand on asphalt 2 / asphalt 2 on sand, % |",
             "|---|---:|---:|---:|---:|---|---|"]
    lines += [f"| {r['agent']} | {r['success_pct']:.1f} | {r['pairs_solved']} | {r['pairs_both_ways']} | {r['pairs_one_way_only']} | "
              f"{r['best_pairs']} | {r['sand_asphalt2_pct'] or '—'} |" for r in rows]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("test2_dirs", nargs="+", type=Path, help="Test II output directories (each with figure6.csv)")
    ap.add_argument("--out", type=Path, required=True, help="folder for test2.md, test2.csv and the best agent's Figure 6")
    a = ap.parse_args(argv)
    rows = []
    for d in a.test2_dirs:
        if not (d / FIGURE6_CSV).exists():
            raise SystemExit(f"{d}: no {FIGURE6_CSV} (not a Test II output directory)")
        rows += agent_summaries(d / FIGURE6_CSV)
    a.out.mkdir(parents=True, exist_ok=True)
    with open(a.out / "test2.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    (a.out / "test2.md").write_text(markdown(rows))
    best = max(rows, key=lambda r: r["success_pct"])
    figure6(figure6_rows(Path(best["source"]) / FIGURE6_CSV, best["agent"]), a.out / f"figure6-{best['agent']}.png")
    print(markdown(rows), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
