"""Does an agent's reversal neuron fire by what it sees? For the agent of each run's Test II
(a network with the reversal neuron, ``trial.reversal_neuron``), the share of steps in which
the neuron reversed the sensor values, and the success, in each of Test II's 30 orderings of
a texture pair (road on ground), from the run's own Test II trials rerun with traces.

    R=docs/results/reversal-neuron/reversal-neuron
    python experiments/reversal_by_texture.py $R/seed-* --out docs/results/reversal-neuron/reversal-by-texture

A neuron that reverses in one ordering of a pair and not in the other is what the paper hoped
for: one strategy for a road darker and a road lighter than its ground. Per agent, the script
counts the pairs whose two orderings' reversed shares differ by more than SWITCH (and, of
those, the pairs followed both ways). The trials are those of RUN/test2/ (its roads per pair,
its sensor preset, its agent), and each ordering's success is checked against RUN/test2's
test2.csv. Writes DIR/reversal-by-texture.csv and DIR/reversal-by-texture.md. Exit status 0.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from roadevo.analysis import tables
from roadevo.analysis.postevaluation_files import POSTEVALUATION_JSON, TEST2_CSV
from roadevo.evaluation.agents import load_agent, run_config
from roadevo.evaluation.outcomes import SOLVED_PCT
from roadevo.evaluation.postevaluation import postevaluation_settings, test2_suite, traced_trials
from roadevo.trial.engine import TRACE_COLUMNS

SWITCH = 0.5
"""Two orderings of a pair 'switch' when their shares of reversed steps differ by more than this."""
REVERSED_COLUMN = TRACE_COLUMNS.index("reversed")


def test2_agent(run: Path) -> tuple[str, int, dict, list[dict]]:
    """(agent label, generation, Test II settings, trial rows) of the run's Test II (RUN/test2/)."""
    settings_file, trials_file = run / "test2" / POSTEVALUATION_JSON, run / "test2" / TEST2_CSV
    if not settings_file.is_file() or not trials_file.is_file():
        raise SystemExit(f"{run}: no finished Test II (expected {settings_file} and {trials_file})")
    rows = tables.read_trials_csv(trials_file)
    labels = {r["agent"] for r in rows}
    if len(labels) != 1:
        raise SystemExit(f"{trials_file}: expected one agent, found {len(labels)}")
    return rows[0]["agent"], int(rows[0]["generation"]), json.loads(settings_file.read_text()), rows


def reversal_by_ordering(run: Path) -> list[dict]:
    """One row per ordering (road texture on ground texture) of the run's Test II agent."""
    label, generation, saved, recorded_rows = test2_agent(run)
    agent = load_agent(run, generation)
    cfg = run_config(agent)
    if not cfg.trial.reversal_neuron:
        raise SystemExit(f"{run}: its network has no reversal neuron (trial.reversal_neuron is false)")
    trials = test2_suite(int(saved["roads_per_pair"]), tile_angles=saved["tile_angles"])
    settings = postevaluation_settings(cfg, saved["sensor_preset"])
    reversed_flags, steps, success = traced_trials(agent.genome, trials, settings, cfg.camera, cfg.environments.texture_seed,
                                                   [REVERSED_COLUMN])
    reversed_share = [float(flags[:n, 0].mean()) for flags, n in zip(reversed_flags, steps)]
    recorded = {int(r["trial"]): int(r["success"]) for r in recorded_rows}
    mismatch = [t.index for t, s in zip(trials, success) if recorded[t.index] != int(s)]
    if mismatch:
        raise SystemExit(f"{run}: the rerun differs from its test2.csv in {len(mismatch)} trials (first {mismatch[0]})")
    orderings: dict[tuple[str, str], list[int]] = {}
    for i, t in enumerate(trials):
        orderings.setdefault((t.road_texture, t.ground_texture), []).append(i)
    return [{"agent": label, "road": road, "ground": ground, "trials": len(idx),
             "reversed_pct": round(100 * float(np.mean([reversed_share[i] for i in idx])), 1),
             "success_pct": round(100 * float(np.mean([success[i] for i in idx])), 1)}
            for (road, ground), idx in orderings.items()]


def pair_summary(rows: list[dict]) -> dict:
    """An agent's pairs that switch (their orderings' reversed shares differ by more than SWITCH)
    and, of those, the pairs followed both ways."""
    by = {(r["road"], r["ground"]): r for r in rows}
    pairs = {tuple(sorted(k)) for k in by}
    switching = [p for p in sorted(pairs)
                 if abs(by[p]["reversed_pct"] - by[p[::-1]]["reversed_pct"]) > 100 * SWITCH]
    both = [p for p in switching if min(by[p]["success_pct"], by[p[::-1]]["success_pct"]) >= SOLVED_PCT]
    reversed_all = float(np.average([r["reversed_pct"] for r in rows], weights=[r["trials"] for r in rows]))
    return {"agent": rows[0]["agent"], "pairs": len(pairs), "reversed_pct": round(reversed_all, 1),
            "switching": len(switching), "switching_both_ways": len(both),
            "switching_pairs": "; ".join("/".join(p) for p in switching)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path, help="run directories with the reversal neuron and a finished test2/")
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)
    rows, summaries = [], []
    for run in args.runs:
        agent_rows = reversal_by_ordering(run)
        rows += agent_rows
        summaries.append(pair_summary(agent_rows))
    args.out.mkdir(parents=True, exist_ok=True)
    tables.write_dicts(args.out / "reversal-by-texture.csv", rows, list(rows[0]))
    lines = [f"| agent | reversed, % of Test II steps | pairs whose orderings differ by > {100 * SWITCH:g} points of reversed "
             "steps | of them followed both ways | those pairs |", "|---|---:|---:|---:|---|"]
    lines += [f"| {s['agent']} | {s['reversed_pct']:.1f} | {s['switching']} of {s['pairs']} | {s['switching_both_ways']} | "
              f"{s['switching_pairs'] or '—'} |" for s in summaries]
    (args.out / "reversal-by-texture.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
