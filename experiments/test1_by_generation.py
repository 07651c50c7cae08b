"""Is a run still improving when it stops? Its Test I agents' worst scene, by generation band:
for each run's test1/test1.csv, every agent's success in its weakest colour scene, averaged
(and the best) over the agents of each band of generations.

    python experiments/test1_by_generation.py docs/results/worst-scene-late-more/worst-scene-late/seed-21?

Test I takes a run's top 100 generations by best fitness, so a band holds only the agents of
its generations that are among them (its count is printed). Prints one line per run.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from roadevo.analysis.tables import read_trials_csv, success_by_scene_per_agent

PAPER_BANDS = ((0, 1000), (1000, 1500), (1500, 1800), (1800, 2000))
"""Generation bands [start, end) over the paper's 2000 generations, finer toward its end."""
LONGER_BAND = 500
"""The width of the bands after generation 2000, as far as a longer run goes."""


def bands_to(last_generation: int) -> list[tuple[int, int]]:
    """The bands that hold every generation up to ``last_generation``: :data:`PAPER_BANDS`,
    then :data:`LONGER_BAND`-wide ones."""
    bands = list(PAPER_BANDS)
    while bands[-1][1] <= last_generation:
        bands.append((bands[-1][1], bands[-1][1] + LONGER_BAND))
    return bands


def worst_scene_by_band(rows: list[dict], bands=None) -> list[tuple[tuple[int, int], int, float, float]]:
    """Per band (by default :func:`bands_to` the last agent's generation): (band, agents, mean
    and best of each agent's worst-scene success %)."""
    agents = {r["agent"]: r["generation"] for r in rows}
    worst = {a: min(by_scene.values()) for a, by_scene in success_by_scene_per_agent(rows).items()}
    out = []
    for lo, hi in bands or bands_to(max(agents.values())):
        inside = [worst[a] for a, g in agents.items() if lo <= g < hi]
        if inside:
            out.append(((lo, hi), len(inside), sum(inside) / len(inside), max(inside)))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path, help="run directories with test1/test1.csv")
    a = ap.parse_args(argv)
    for run in a.runs:
        bands = worst_scene_by_band(read_trials_csv(run / "test1" / "test1.csv"))
        print(f"{run.name}: " + "; ".join(f"[{lo}, {hi}) {n} agents, worst scene mean {m:.1f} %, best {b:.1f} %"
                                          for (lo, hi), n, m, b in bands))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
