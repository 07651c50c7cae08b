"""Do agents follow a Test II texture pair one way only because they see one polarity? For each
pair an agent follows one way only (one ordering's success at least 50 %, the other's below),
whether the road it follows is darker or lighter than its ground, by the textures' mean grey
level (R + G + B) / 3 (``roadevo.scene.texture.PALETTES``; a proxy for what an agent's own mix
sees). An agent that detects "road darker than ground" (or lighter) follows its one-way pairs in
one polarity; one that does not has no reason to.

    python experiments/test2_polarity.py docs/results/default-more/default/seed-*/test2 --out DIR

Each argument is a Test II output directory with its ``figure6.csv``. Prints and writes
DIR/polarity.md and DIR/polarity.csv: per agent its one-way pairs followed with the darker and
with the lighter road and the road textures they are, and over all agents how many one-way pairs lie in their agent's majority
polarity, with the exact probability of at least that many if each pair's polarity were a fair
coin (the null of no polarity preference; an agent's majority is taken from its own pairs, so
the null distribution is that of the sum of max(K, n − K) over agents, K ~ Binomial(n, 1/2)),
and how many agents keep to one polarity over roads of several textures (an agent that can
follow one road texture only would look polarity-bound without being so).
"""

from __future__ import annotations

import argparse
import csv
from math import comb
from pathlib import Path

from roadevo.analysis.postevaluation_files import FIGURE6_CSV
from roadevo.evaluation.outcomes import SOLVED_PCT  # an ordering is followed at the solving rule's line
from roadevo.scene.texture import PALETTES


def grey_level(texture: str) -> float:
    """The mean grey level (R + G + B) / 3 of a Test II texture's palette."""
    return sum(PALETTES[texture][0]) / 3.0


def one_way_pairs(figure6_csv: Path) -> dict[str, list[tuple[str, bool]]]:
    """Per agent, for each pair it follows one way only: (the followed road's texture, whether
    that road is the darker of the two)."""
    with open(figure6_csv, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise SystemExit(f"{figure6_csv}: no rows")
    out: dict[str, list[tuple[str, bool]]] = {}
    for r in rows:
        a_on_b = float(r["a_on_b_success_pct"]) >= SOLVED_PCT
        b_on_a = float(r["b_on_a_success_pct"]) >= SOLVED_PCT
        flags = out.setdefault(r["agent"], [])
        if a_on_b != b_on_a:
            road, ground = (r["texture_a"], r["texture_b"]) if a_on_b else (r["texture_b"], r["texture_a"])
            flags.append((road, grey_level(road) < grey_level(ground)))
    return out


def majority_sum_p_value(sizes: list[int], observed: int) -> float:
    """P(Σ max(K_i, n_i − K_i) ≥ observed) for independent K_i ~ Binomial(n_i, 1/2)."""
    total = {0: 1.0}
    for n in sizes:
        one: dict[int, float] = {}
        for k in range(n + 1):
            m = max(k, n - k)
            one[m] = one.get(m, 0.0) + comb(n, k) / 2.0**n
        total = _convolve(total, one)
    return min(1.0, sum(p for s, p in total.items() if s >= observed))


def _convolve(a: dict[int, float], b: dict[int, float]) -> dict[int, float]:
    out: dict[int, float] = {}
    for x, px in a.items():
        for y, py in b.items():
            out[x + y] = out.get(x + y, 0.0) + px * py
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("test2_dirs", nargs="+", type=Path, help="Test II output directories (each with figure6.csv)")
    ap.add_argument("--out", type=Path, required=True, help="folder for polarity.md and polarity.csv")
    a = ap.parse_args(argv)
    agents: dict[str, list[tuple[str, bool]]] = {}
    for d in a.test2_dirs:
        if not (d / FIGURE6_CSV).exists():
            raise SystemExit(f"{d}: no {FIGURE6_CSV} (not a Test II output directory)")
        agents.update(one_way_pairs(d / FIGURE6_CSV))
    rows = []
    for agent, pairs_of_agent in agents.items():
        darker = sum(d for _, d in pairs_of_agent)
        rows.append({"agent": agent, "one_way_pairs": len(pairs_of_agent), "darker_road": darker,
                     "lighter_road": len(pairs_of_agent) - darker,
                     "road_textures": " ".join(sorted({road for road, _ in pairs_of_agent}))})
    # a texture-specific agent (one road it can follow) would look polarity-bound too: count the
    # agents whose one-way pairs span several road textures and keep to one polarity
    several = [r for r in rows if len(r["road_textures"].split()) > 1]
    one_polarity = sum(min(r["darker_road"], r["lighter_road"]) == 0 for r in several)
    in_majority = sum(max(r["darker_road"], r["lighter_road"]) for r in rows)
    pairs = sum(r["one_way_pairs"] for r in rows)
    p = majority_sum_p_value([r["one_way_pairs"] for r in rows], in_majority)
    a.out.mkdir(parents=True, exist_ok=True)
    with open(a.out / "polarity.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    lines = ["| agent | pairs followed one way only | with the darker road | with the lighter road | road textures followed one way |",
             "|---|---:|---:|---:|---|"]
    lines += [f"| {r['agent']} | {r['one_way_pairs']} | {r['darker_road']} | {r['lighter_road']} | {r['road_textures']} |" for r in rows]
    lines += ["", f"{len(rows)} agents, {pairs} pairs followed one way only, {sum(r['darker_road'] for r in rows)} with the darker "
              f"road; {in_majority} of {pairs} in their agent's majority polarity (if polarity were a fair coin: "
              f"P(at least that many) = {p:.2g}). {len(several)} agents follow roads of more than one texture one way only, "
              f"{one_polarity} of them all in one polarity."]
    (a.out / "polarity.md").write_text("\n".join(lines) + "\n")
    print(lines[-1])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
