"""What the agents of flat generations do: replays each flat generation's fittest genome.

A generation is flat when its fitness standard deviation is below
``roadevo.optim.restarts.FLAT_STD``: all of its genomes score alike, so selection ranks
noise. For up to ``--per-run`` flat generations of each run (evenly spaced over them), this
replays the generation's fittest genome (``best_genomes.npy``) on that generation's own
environments and reports, per trial, how much of it both wheels spent at the robot's top
speed, their mean speed as a share of it, how far the heading turned and how much the colour
mix moved. A run with no flat
generation is listed with zeros. ``--last`` examines each run's last generation instead,
flat or not (e.g. to compare with the GA's varied blind populations).

    python experiments/flat_generation_anatomy.py docs/results/reliable-screen/{cma-es,snes}/seed-* \\
        docs/results/reliable-screen/diverse-roads/seed-205 --out docs/results/flat-generations

Writes OUT/trials.csv (one row per replayed trial) and OUT/runs.md / OUT/runs.csv (per run,
with whether the run escaped the blind driver by ``roadevo.evaluation.outcomes``), and ends
runs.md with the escapes of the runs with at least ``--trapped`` flat generations against
the others' (Fisher's exact test).
"""

from __future__ import annotations

import argparse
import csv
import statistics
import sys
from pathlib import Path

import numpy as np

import roadevo
from roadevo.evaluation.outcomes import fisher_exact_test, run_outcome
from roadevo.evolution.rundir import CONFIG_FILE, best_genome_of
from roadevo.optim.restarts import FLAT_STD, restart_generations

FULL_SPEED_TOLERANCE = 1e-6
"""Relative distance from the top wheel speed within which a wheel counts as at full speed
(a saturated motor neuron gives the top speed to the last bit or within rounding)."""


def flat_stretches(stds: list[float]) -> list[int]:
    """The lengths of the runs of consecutive flat generations, in order."""
    out, run = [], 0
    for std in stds:
        if std < FLAT_STD:
            run += 1
        elif run:
            out.append(run)
            run = 0
    return out + [run] if run else out


def sampled_generations(numbers: list[int], per_run: int) -> list[int]:
    """Up to ``per_run`` of ``numbers``, evenly spaced, the first and last included."""
    if len(numbers) <= per_run:
        return list(numbers)
    return [numbers[i] for i in np.linspace(0, len(numbers) - 1, per_run).round().astype(int)]


def trial_anatomy(trace: np.ndarray, top_speed: float) -> dict:
    columns = {name: trace[:, i] for i, name in enumerate(roadevo.TRACE_COLUMNS)}
    at_top = np.isclose(columns["s_left"], top_speed, rtol=FULL_SPEED_TOLERANCE) & np.isclose(
        columns["s_right"], top_speed, rtol=FULL_SPEED_TOLERANCE)
    mix = np.stack([columns["alpha"], columns["beta"], columns["gamma"]], axis=1)
    speed = (columns["s_left"] + columns["s_right"]) / (2.0 * top_speed)
    return {"steps": len(trace), "full_speed_share": float(at_top.mean()), "mean_speed_of_top": float(speed.mean()),
            "heading_range_deg": float(np.degrees(np.ptp(columns["heading"]))),
            "mix_std_max": float(mix.std(axis=0).max()),
            "alpha": float(mix[:, 0].mean()), "beta": float(mix[:, 1].mean()), "gamma": float(mix[:, 2].mean())}


def examine_run(run: Path, per_run: int, last: bool) -> tuple[dict, list[dict]]:
    if not (run / CONFIG_FILE).exists():
        raise SystemExit(f"{run}: not a run directory (no {CONFIG_FILE})")
    cfg = roadevo.load_config(run / CONFIG_FILE)
    records = roadevo.read_generations(run)
    best = roadevo.load_best_genomes(run)
    flat = [r["generation"] for r in records if r["std_fitness"] < FLAT_STD]
    chosen = [records[-1]["generation"]] if last else sampled_generations(flat, per_run)
    top_speed = cfg.robot.max_wheel_speed_mm_s
    trials = []
    for g in chosen:
        for k, env in enumerate(roadevo.draw_environments(cfg, g)):
            summary, trace = roadevo.replay_trial(best_genome_of(best, g, run), env, config=cfg)
            trials.append({"run": str(run), "generation": g, "environment": k, "scene": env.scene.name,
                           "std_fitness": records[g]["std_fitness"], "fitness": summary["fitness"],
                           **trial_anatomy(trace, top_speed)})
    full = [t["full_speed_share"] for t in trials]
    stds = [r["std_fitness"] for r in records]
    stretches = flat_stretches(stds)
    summary = {"run": str(run), "generations": len(records), "escaped": int(run_outcome(records).escaped), "flat_generations": len(flat),
               "first_flat": flat[0] if flat else "", "flat_stretches": len(stretches), "longest_flat_stretch": max(stretches, default=0),
               "restarts": len(restart_generations(stds, cfg.optimizer.restart)),
               "examined_generations": len(chosen), "trials": len(trials),
               "trials_all_at_full_speed": sum(x == 1.0 for x in full),
               "full_speed_share_median": statistics.median(full) if full else "",
               "mean_speed_of_top_median": statistics.median(t["mean_speed_of_top"] for t in trials) if trials else "",
               "heading_range_deg_max": max((t["heading_range_deg"] for t in trials), default=""),
               "mix_std_max": max((t["mix_std_max"] for t in trials), default="")}
    return summary, trials


def write_csv(path: Path, rows: list[dict]) -> None:
    if not rows:
        path.write_text("")
        return
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def trapped_summary(runs: list[dict], trapped: int) -> str:
    """Escapes of the runs with >= ``trapped`` flat generations against the others'."""
    inside = [r for r in runs if r["flat_generations"] >= trapped]
    outside = [r for r in runs if r["flat_generations"] < trapped]
    k1, k2 = sum(r["escaped"] for r in inside), sum(r["escaped"] for r in outside)
    test = (f"Fisher's exact test p = {fisher_exact_test(k1, len(inside), k2, len(outside)):.2g}" if inside and outside
            else "no test: one group is empty")
    return (f"Runs with >= {trapped} flat generations: {len(inside)}, of which {k1} escaped the blind driver; "
            f"the other {len(outside)}: {k2} escaped ({test}).\n")


def markdown(runs: list[dict], last: bool) -> str:
    f = lambda v, d=2: "—" if v == "" else (f"{v:.{d}f}" if isinstance(v, float) else str(v))  # noqa: E731
    what = "last generation" if last else "flat generations examined"
    lines = [f"| run | generations | escaped | flat generations (first) | flat stretches, longest | restarts | {what} | trials | trials with both wheels at top speed "
             "every step | full-speed share (median) | mean speed / top speed (median) | heading range, max ° | colour-mix std, max |",
             "|---|---:|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in runs:
        first = f" ({r['first_flat']})" if r["first_flat"] != "" else ""
        lines.append(f"| {r['run']} | {r['generations']} | {'yes' if r['escaped'] else 'no'} | {r['flat_generations']}{first} | "
                     f"{r['flat_stretches']}, {r['longest_flat_stretch']} | {r['restarts']} | {r['examined_generations']} | "
                     f"{r['trials']} | {r['trials_all_at_full_speed']} | {f(r['full_speed_share_median'])} | {f(r['mean_speed_of_top_median'], 3)} | "
                     f"{f(r['heading_range_deg_max'], 1)} | {f(r['mix_std_max'], 3)} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path, help="run directories")
    ap.add_argument("--out", type=Path, required=True, help="directory for trials.csv, runs.csv and runs.md")
    ap.add_argument("--per-run", type=int, default=10, help="flat generations replayed per run (default 10)")
    ap.add_argument("--last", action="store_true", help="the last generation of each run instead of its flat ones")
    ap.add_argument("--trapped", type=int, default=100, help="flat generations that make a run trapped, for the "
                    "summary line (default 100)")
    args = ap.parse_args(argv)
    if args.per_run < 1:
        raise SystemExit("--per-run must be >= 1")
    runs, trials = [], []
    for run in args.runs:
        summary, rows = examine_run(run, args.per_run, args.last)
        runs.append(summary)
        trials += rows
    args.out.mkdir(parents=True, exist_ok=True)
    write_csv(args.out / "trials.csv", trials)
    write_csv(args.out / "runs.csv", runs)
    report = markdown(runs, args.last) + "\n" + trapped_summary(runs, args.trapped)
    (args.out / "runs.md").write_text(report)
    print(report, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
