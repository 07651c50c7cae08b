"""Dynamic colour perception, measured (issue 10, item 4): for each run's best agent, per scene,
the mean weight of the noise channel and of each informative channel over its Test I trials,
how fast the mix settles, a figure of alpha, beta, gamma over time, and how many runs produce an
agent that gives the noise channel <= 0.2 in every scene (which no fixed mix can).

A channel's weight is its share of the mix (roadevo.evaluation.perception): in the paper's RGB,
alpha, beta and gamma themselves; a run in another colour space (trial.colour_space) has its
alpha, beta, gamma weight that space's components, and the table names them.

    python experiments/colour_perception.py RUN_DIR... --test1 TEST1_DIR --out DIR

The agent of a run is its best Test I agent (Table 2 order: most successes, then mean distance) in
TEST1_DIR/test1.csv, or without --test1 in the run's own RUN_DIR/test1/test1.csv (where
`roadevo campaign` post-steps put it), or without either the run's fittest generation. Writes DIR/perception.csv,
DIR/perception.md and DIR/colour-over-time-AGENT.png.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
from pathlib import Path

from roadevo.analysis import tables
from roadevo.analysis.figures import colour_over_time_figure
from roadevo.camera.colour_space import COMPONENT_NAMES, DEFAULT_COLOUR_SPACE
from roadevo.evaluation.agents import load_agent, run_config, run_label
from roadevo.evaluation.outcomes import wilson_interval
from roadevo.evaluation.perception import NOISE_WEIGHT_LIMIT, colour_strategy, perceives_dynamically


def best_test1_generation(test1_csv: Path) -> dict[str, int]:
    """Run label -> generation of its best Test I agent, in Table 2 order (most successes, then
    the longer mean distance of its failed trials), as every Test I summary chooses it."""
    summaries = tables.best_per_run(tables.summarise_agents(tables.read_trials_csv(test1_csv)))
    return {str(s.run): int(s.generation) for s in summaries}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path, help="run directories")
    ap.add_argument("--test1", type=Path, help="a `roadevo test1` output directory holding these runs")
    ap.add_argument("--out", type=Path, default=Path("perception"))
    args = ap.parse_args(argv)
    shared = best_test1_generation(args.test1 / "test1.csv") if args.test1 else {}
    args.out.mkdir(parents=True, exist_ok=True)
    labels = [run_label(run) for run in args.runs]
    rows, dynamic = [], 0
    for run, label in zip(args.runs, labels):
        own = run / "test1" / "test1.csv"
        # a run's own Test I names its agent; a shared file names runs by label (seed)
        generation = shared.get(label) if args.test1 else (best_test1_generation(own).get(label) if own.exists() else None)
        agent = load_agent(run, generation)
        if labels.count(label) > 1:  # runs of one seed in several variants: name the variant too
            agent = dataclasses.replace(agent, label=f"{run.parent.name}/{agent.label}")
        strategies = colour_strategy(agent)
        space = run_config(agent).trial.colour_space
        dynamic += perceives_dynamically(strategies)
        colour_over_time_figure(agent.label, strategies, args.out / f"colour-over-time-{agent.label.replace('/', '-')}.png",
                                run_config(agent).robot.step_s, colour_space=space)
        for s in strategies:
            informative = [c for c in range(3) if c != s.noise_channel]
            rows.append(dict(agent=agent.label, scene=s.scene, noise_channel="RGB"[s.noise_channel],
                             alpha=round(s.mean_weights[0], 3), beta=round(s.mean_weights[1], 3), gamma=round(s.mean_weights[2], 3),
                             noise_weight=round(s.noise_weight, 3),
                             informative_weights=" / ".join(f"{'RGB'[c]} {s.channel_weights[c]:.2f}" for c in informative),
                             settle_steps_median=s.settle_step_median, success_pct=round(s.success_pct, 1),
                             dynamic=int(perceives_dynamically(strategies)),
                             reversed_pct="" if s.reversed_share is None else round(100 * s.reversed_share, 1),
                             colour_space=space))
        print(f"{agent.label}: noise weights " + ", ".join(f"scene {s.scene} {s.noise_weight:.2f}" for s in strategies)
              + "; success " + ", ".join(f"{s.success_pct:.0f} %" for s in strategies))
    with open(args.out / "perception.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    n = len(args.runs)
    lo, hi = wilson_interval(dynamic, n)
    reversal = any(r["reversed_pct"] != "" for r in rows)  # a column only for networks with the reversal neuron
    spaces = any(r["colour_space"] != DEFAULT_COLOUR_SPACE for r in rows)  # and one for runs mixing another space's components
    lines = ["| agent | scene |" + (" α, β, γ weight |" if spaces else "") + " noise channel | α | β | γ | noise weight | "
             "settles after (steps, median) | Test I success % |" + (" reversed, % of steps |" if reversal else ""),
             "|---|---:|" + ("---|" if spaces else "") + "---|---:|---:|---:|---:|---:|---:|" + ("---:|" if reversal else "")]
    lines += [f"| {r['agent']} | {r['scene']} |" + (f" {' '.join(COMPONENT_NAMES[r['colour_space']])} |" if spaces else "")
              + f" {r['noise_channel']} | {r['alpha']:.2f} | {r['beta']:.2f} | {r['gamma']:.2f} | "
              f"{r['noise_weight']:.2f} | {r['settle_steps_median']:g} | "
              f"{r['success_pct']:.1f} |" + (f" {r['reversed_pct'] if r['reversed_pct'] != '' else '—'} |" if reversal else "")
              for r in rows]
    lines += ["", f"Runs whose agent gives the noise channel <= {NOISE_WEIGHT_LIMIT} in every scene: {dynamic} of {n} "
              f"(95 % interval {lo:.2f}–{hi:.2f})."]
    (args.out / "perception.md").write_text("\n".join(lines) + "\n")
    print(lines[-1])


if __name__ == "__main__":
    main()
