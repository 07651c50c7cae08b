"""The paper's GA against CMA-ES and SNES on the same number of trial evaluations.

    python experiments/compare_optimizers.py --out runs/compare

runs, for each optimiser, ``--seeds`` independent runs (default 5, seeds 1..5; side by side,
one per core, as ``roadevo evolve --runs``) of the base config (the paper's, or ``--config``) with as many
generations as ``--evaluations`` trial evaluations allow (default 2000 × 60 × 6 = 720 000,
the paper's budget: 2000 generations for a population of 60). Then Test I (225 trials) of
each run's ``--top`` fittest generations, and a table in OUT/comparison.md (and
comparison.json) with, per optimiser:

- escaped: runs that escaped the blind driver (the straight full-speed optimum nine of our
  ten GA runs stopped at: docs/results.md), and followers: runs whose best individuals follow
  the road — both by the rules of ``roadevo.evaluation.outcomes``, from generations.csv;
- solved: runs whose best Test I agent succeeds in ≥ 50 % of the trials of each of the three
  colour scenes;
- best Test I: the best agent's success % (the best run's, and the median over runs);
- flat generations: generations whose fitness standard deviation is below
  ``roadevo.optim.restarts.FLAT_STD`` (every genome scores alike: docs/results.md, "Flat
  generations"), the median over runs;
- wall time: a run's summed generation seconds (evaluation + ask/tell; each run on one core).

The "best Test I agent" of a run is the first of its agents in Table 2 order (highest Test I
success; ties: the higher mean distance of the failed trials), as in ``roadevo test1``. Restartable: killed, it resumes every run where its checkpoint left it
and skips the Test I results already written (OUT/NAME/seed-S/test1-outcomes.npz).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from roadevo.evaluation.outcomes import solves_all_scenes
from roadevo.optim.restarts import FLAT_STD


def budgeted_config(base, name: str, evaluations: int):
    """``base`` with optimiser ``name`` and the generations that spend ``evaluations`` trials."""
    import roadevo

    cfg = roadevo.resolve_config(base, optimizer={"name": name})
    opt = roadevo.get_optimizer(name)
    per_generation = opt.population_size(opt.params_of(cfg)) * cfg.environments.roads_per_generation * len(cfg.environments.scenes)
    generations = evaluations // per_generation
    if generations < 1:
        raise SystemExit(f"--evaluations {evaluations} is less than one generation of {name} ({per_generation} trials)")
    return roadevo.resolve_config(cfg, generations=generations), generations * per_generation


def evolve_runs(cfg, out: Path, seeds: int, quiet: bool, workers: int) -> None:
    from roadevo.campaigns.multirun import Backend, evolve_many

    started = any((out / f"seed-{cfg.seed + i}" / "config.toml").exists() for i in range(seeds))
    evolve_many(cfg, out, seeds, resume=started, quiet=quiet, backend=Backend(workers=workers))


def test1_of_run(run: Path, top: int, trials: list) -> dict:
    """The run's best Test I agent (Table 2 order, as everywhere in roadevo): its success overall
    and per scene, and whether it solves all three."""
    from roadevo.analysis.tables import best_agent
    from roadevo.evaluation.postevaluation import Outcomes, evaluate_agents, select_test1_agents, trial_rows

    agents = select_test1_agents(run, top)
    generations = np.array([a.generation for a in agents])
    cache = run / "test1-outcomes.npz"
    outcomes = None
    if cache.exists():
        with np.load(cache) as z:
            fields = {name: z[name] for name in Outcomes.__dataclass_fields__ if name in z.files}
            same = z["generations"].tolist() == generations.tolist()
        if same and len(fields) == len(Outcomes.__dataclass_fields__) and fields["success"].shape == (len(agents), len(trials)):
            outcomes = Outcomes(**fields)
    if outcomes is None:
        outcomes = evaluate_agents(agents, trials)
        np.savez(cache, generations=generations, **{name: getattr(outcomes, name) for name in Outcomes.__dataclass_fields__})
    summary, per_scene = best_agent(trial_rows(agents, trials, outcomes))
    per_scene = {s: per_scene.get(s, 0.0) for s in sorted({t.scene for t in trials})}
    return {
        "best_agent": summary.agent,
        "best_test1_pct": summary.success_pct,
        "scene_pct": per_scene,
        "solved": solves_all_scenes(per_scene),
    }


def summarise(name: str, runs: list[dict], evaluations: int) -> dict:
    best = [r["best_test1_pct"] for r in runs]
    return {
        "optimizer": name, "runs": len(runs), "trial_evaluations_per_run": evaluations,
        "escaped": sum(r["escaped"] for r in runs), "followers": sum(r["follower"] for r in runs),
        "solved_all_three_scenes": sum(r["solved"] for r in runs),
        "best_test1_pct_max": max(best), "best_test1_pct_median": statistics.median(best),
        "flat_generations_median": statistics.median(r["flat_generations"] for r in runs),
        "wall_hours_per_run_median": statistics.median(r["wall_seconds"] for r in runs) / 3600,
    }


def markdown(summaries: list[dict], runs: dict[str, list[dict]]) -> str:
    lines = ["| optimiser | runs | trial evaluations / run | escaped the blind driver | road followers | solved all three scenes | "
             "best Test I % (best run; median) | flat generations (median) | wall time / run (median, h) |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for s in summaries:
        lines.append(f"| {s['optimizer']} | {s['runs']} | {s['trial_evaluations_per_run']} | {s['escaped']} | {s['followers']} | "
                     f"{s['solved_all_three_scenes']} | {s['best_test1_pct_max']:.2f}; {s['best_test1_pct_median']:.2f} | "
                     f"{s['flat_generations_median']:g} | "
                     f"{s['wall_hours_per_run_median']:.3f} |")
    lines += ["", "| optimiser | seed | generations | best fitness | escaped (generation) | best Test I agent | Test I % | "
              "scene 1 / 2 / 3 % | solved | flat generations |", "|---|---:|---:|---:|---|---|---:|---|---|---:|"]
    for name, rs in runs.items():
        for r in rs:
            scenes = " / ".join(f"{p:.1f}" for p in r["scene_pct"].values())
            escaped = f"yes ({r['escape_generation']})" if r["escaped"] else "no"
            lines.append(f"| {name} | {r['seed']} | {r['generations']} | {r['best_fitness']:.1f} | {escaped} | {r['best_agent']} | "
                         f"{r['best_test1_pct']:.2f} | {scenes} | {'yes' if r['solved'] else 'no'} | {r['flat_generations']} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, required=True, help="directory of the runs and the report (OUT/NAME/seed-S)")
    ap.add_argument("--config", type=Path, help="base config (default: the paper's experiment)")
    ap.add_argument("--optimizers", nargs="+", default=["ga", "cma-es", "snes"])
    ap.add_argument("--seeds", type=int, default=5, help="runs per optimiser (default 5)")
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--evaluations", type=int, default=2000 * 60 * 6, help="trial evaluations per run (default 720000)")
    ap.add_argument("--top", type=int, default=10, help="fittest generations of each run that Test I evaluates (default 10)")
    ap.add_argument("--test1-trials", type=int, help="only the last N Test I trials (smoke tests; default all 225)")
    ap.add_argument("--workers", type=int, default=0, help="runs evolved side by side (default: one per core, "
                    "as roadevo evolve --runs)")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    if args.seeds < 1:
        raise SystemExit("--seeds must be >= 1")

    import roadevo
    from roadevo.evaluation.outcomes import run_outcome

    base = roadevo.resolve_config(args.config, seed=args.first_seed)
    trials = roadevo.test1_suite()[-args.test1_trials if args.test1_trials else 0:]
    runs: dict[str, list[dict]] = {}
    summaries = []
    for name in args.optimizers:
        cfg, evaluations = budgeted_config(base, name, args.evaluations)
        out = args.out / name
        t0 = time.perf_counter()
        evolve_runs(cfg, out, args.seeds, args.quiet, args.workers)
        if not args.quiet:
            print(f"{name}: evolution {time.perf_counter() - t0:.0f} s; Test I of {args.seeds} runs ...", flush=True)
        runs[name] = []
        for i in range(args.seeds):
            run = out / f"seed-{cfg.seed + i}"
            rows = roadevo.read_generations(run)
            best = max(rows, key=lambda r: r["best_fitness"])
            outcome = run_outcome(rows)
            runs[name].append({"seed": cfg.seed + i, "generations": len(rows), "best_fitness": best["best_fitness"],
                               "escaped": outcome.escaped, "escape_generation": outcome.escape_generation,
                               "follower": outcome.follower, "wall_seconds": sum(r["seconds"] for r in rows),
                               "flat_generations": sum(r["std_fitness"] < FLAT_STD for r in rows),
                               **test1_of_run(run, args.top, trials)})
        summaries.append(summarise(name, runs[name], evaluations))
    report = markdown(summaries, runs)
    (args.out / "comparison.md").write_text(report)
    (args.out / "comparison.json").write_text(json.dumps({"summaries": summaries, "runs": runs,
                                                           "test1_trials": len(trials), "top": args.top}, indent=1) + "\n")
    print(report, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
