"""Runs judged by Test I, grouped by reading (issue 10): per run its outcome (escaped, follower)
and its best Test I agent per colour scene; per reading how many runs solve all three scenes
(counts of n with 95 % Wilson intervals, the rules of ``roadevo.evaluation.outcomes``), and each
reading against a baseline: Fisher's exact test on the counts, an exact Mann–Whitney test on the
runs' best Test I success; and its count of runs solving all three against the paper's 2 of 10.

    python experiments/summarise_test1.py docs/results/runs/seed-{1..10} \\
        docs/results/screen/runs/lab/seed-* --test1 docs/results/test1 --out docs/results/lab-2000

A run's Test I is its own RUN/test1/ (as `roadevo campaign` post-steps write it) or, for runs
tested together, the --test1 directory whose test1.csv has the run's rows; a run that a --retest
directory's postevaluation.json names (by its path, as `roadevo test1` was given it) is judged
by that directory's rows instead, e.g. the same agents on another reading's Test I
(`roadevo test1 --tile-angles`). A run's reading is the
file of experiments/readings/ whose gene ranges, selection, noise amplitude, start heading and
reading of tile angles its config.toml has, or for runs inside a folder given as ``--group NAME=FOLDER`` that NAME (runs of
one reading that differ in something else, such as a campaign's variant).
Per run it also counts the Test I agents that meet the rule in every scene, whichever is
best: a diagnostic of how near a run came (the rule itself judges the run's best agent only),
and, where the run has a Test II of its best Test I agent (RUN/test2/figure6.csv, as the campaign
post-step writes it), that agent's Test II success; per reading the best of those.
Writes OUT/runs.csv, OUT/runs.md, OUT/readings.md and, per reading, Table 2 and Figure 4 of its
runs' Test I trials put together in OUT/READING/ (table2.md/.csv, figure4.png/.csv).
"""

from __future__ import annotations

import argparse
import csv
import json
import statistics
from pathlib import Path

from roadevo.analysis.postevaluation_files import write_test1_tables
from roadevo.analysis.postevaluation_files import FIGURE6_CSV
from roadevo.analysis.tables import read_trials_csv, success_by_scene_per_agent, test2_success_pct
from roadevo.campaigns.runs_csv import RUNS_CSV, runs_csv_row
from roadevo.config import load_config
from roadevo.evaluation.agents import run_label
from roadevo.evaluation.outcomes import PAPER_SOLVED_RUNS, fisher_exact_test, rank_sum_test, solves_all_scenes, wilson_interval
from roadevo.evaluation.outcomes import format_p_value as p_value
from roadevo.evaluation.postevaluation import TEST1_SCENES

READINGS = Path(__file__).resolve().parent / "readings"


def reading_key(cfg) -> tuple:
    """What a reading file fixes: gene ranges, selection, noise amplitude, start heading, tile
    angles, scene contrast."""
    return (cfg.genes, cfg.ga.selection, cfg.trial.noise_amplitude, cfg.environments.start_heading_deg,
            cfg.environments.tile_angles, cfg.environments.scene_contrast)


def reading_of(run: Path) -> str:
    cfg = load_config(run / "config.toml")
    for path in sorted(READINGS.glob("*.toml")):
        if reading_key(load_config(path)) == reading_key(cfg):
            return path.stem
    return "other"


def agents_meeting_the_rule(trials: list[dict]) -> int:
    """How many of the agents in these Test I rows succeed in at least 50 % of each scene's trials."""
    return sum(solves_all_scenes(by_scene) for by_scene in success_by_scene_per_agent(trials).values())


def test2_of(run: Path, agent: str) -> float | str:
    """The Test II success % of ``agent`` in the run's own test2/ ('' when it has none)."""
    path = run / "test2" / FIGURE6_CSV
    if not path.exists():
        return ""
    with open(path, newline="") as f:
        return test2_success_pct(list(csv.DictReader(f))).get(agent, "")


def retested_runs(directories: list[Path]) -> dict[Path, list[dict]]:
    """The Test I rows of each run that these `roadevo test1` output directories tested, by the
    run's resolved path (from postevaluation.json; its rows are keyed by the run's label)."""
    out: dict[Path, list[dict]] = {}
    for d in directories:
        info = json.loads((d / "postevaluation.json").read_text())
        path_of = {run_label(Path(a["run"])): Path(a["run"]).resolve() for a in info["agents"] if a["run"] is not None}
        for row in read_trials_csv(d / "test1.csv"):
            out.setdefault(path_of[str(row["run"])], []).append(row)
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", type=Path, help="run directories")
    ap.add_argument("--test1", type=Path, action="append", default=[], help="a `roadevo test1` output directory holding some of the runs")
    ap.add_argument("--retest", type=Path, action="append", default=[],
                    help="a `roadevo test1` output directory whose runs are judged by its rows instead of their own Test I")
    ap.add_argument("--baseline", default="first", help="the reading every other is compared with (default: first)")
    ap.add_argument("--group", action="append", default=[], metavar="NAME=FOLDER",
                    help="runs inside FOLDER are the group NAME instead of their reading (repeatable)")
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)
    groups = []
    for spec in args.group:
        name, sep, folder = spec.partition("=")
        if not sep or not name or not folder:
            raise SystemExit(f"--group {spec!r}: expected NAME=FOLDER")
        groups.append((name, Path(folder).resolve()))
    shared: dict[str, list[dict]] = {}
    for d in args.test1:
        for row in read_trials_csv(d / "test1.csv"):
            shared.setdefault(str(row["run"]), []).append(row)
    retested = retested_runs(args.retest)
    rows, trials_of = [], {}
    for run in args.runs:
        own = run / "test1" / "test1.csv"
        label = run_label(run)
        if run.resolve() in retested:
            trials = retested[run.resolve()]
        elif not own.exists() and label not in shared:
            raise SystemExit(f"{run}: no Test I: neither {own} nor rows of run {label} in any --test1 directory")
        else:
            trials = read_trials_csv(own) if own.exists() else shared[label]
        reading = next((name for name, folder in groups if folder in run.resolve().parents), None) or reading_of(run)
        row = runs_csv_row(reading, int(load_config(run / "config.toml").seed), run, trials, table_dir=args.out)
        rows.append(row | {"test1_agents": len({t["agent"] for t in trials}), "test1_agents_meeting_rule": agents_meeting_the_rule(trials),
                           "test2_success_pct": test2_of(run, row["test1_agent"])})
        trials_of.setdefault(reading, []).extend(trials)
    args.out.mkdir(parents=True, exist_ok=True)
    for reading, trials in trials_of.items():
        (args.out / reading).mkdir(exist_ok=True)
        write_test1_tables(trials, args.out / reading)
    columns = list(rows[0])
    with open(args.out / RUNS_CSV, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns, lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    md = ["| reading | seed | generations | escaped | follower | best Test I agent | Test I % | " +
          " | ".join(f"scene {s} %" for s in TEST1_SCENES) + " | solves all three | Test I agents meeting the rule | its Test II % |",
          "|---|---:|---:|---|---|---|---:|" + "---:|" * len(TEST1_SCENES) + "---|---:|---:|"]
    for r in rows:
        md.append(f"| {r['variant']} | {r['seed']} | {r['generations']} | {'yes' if r['escaped'] else 'no'} | "
                  f"{'yes' if r['follower'] else 'no'} | {r['test1_agent']} | {r['test1_success_pct']:.1f} | " +
                  " | ".join(f"{r[f'test1_scene{s}_pct']:.1f}" for s in TEST1_SCENES) +
                  f" | {'**yes**' if r['solves_all_scenes'] else 'no'} | {r['test1_agents_meeting_rule']} of {r['test1_agents']} | "
                  f"{'—' if r['test2_success_pct'] == '' else format(r['test2_success_pct'], '.1f')} |")
    (args.out / "runs.md").write_text("\n".join(md) + "\n")
    by_reading: dict[str, list[dict]] = {}
    for r in rows:
        by_reading.setdefault(r["variant"], []).append(r)
    base = by_reading.get(args.baseline)
    lines = ["| reading | runs | generations | escaped (95 %) | followers (95 %) | solve all three (95 %) | best Test I: max, median | best Test II (agent) | vs " +
             f"{args.baseline}: escaped (Fisher p) | solve all three (Fisher p) | best Test I (Mann–Whitney U/n1n2, p) | "
             f"solve all three vs the paper's {PAPER_SOLVED_RUNS[0]} of {PAPER_SOLVED_RUNS[1]} (Fisher p) |",
             "|---|---:|---|---|---|---|---|---|---|---|---|---|"]
    for name, rs in by_reading.items():
        n = len(rs)
        cells = []
        for key in ("escaped", "follower", "solves_all_scenes"):
            k = sum(int(r[key]) for r in rs)
            lo, hi = wilson_interval(k, n)
            cells.append(f"{k} of {n} ({lo:.2f}–{hi:.2f})")
        best = [r["test1_success_pct"] for r in rs]
        gens = sorted({r["generations"] for r in rs})
        versus = ["—", "—", "—"]
        if base is not None and name != args.baseline:
            versus = [f"p = {p_value(fisher_exact_test(sum(int(r[key]) for r in rs), n, sum(int(r[key]) for r in base), len(base)))}"
                      for key in ("escaped", "solves_all_scenes")]
            u, p = rank_sum_test(best, [r["test1_success_pct"] for r in base])
            versus.append(f"{u / (n * len(base)):.2f}, p = {p_value(p)}")
        solved = sum(int(r["solves_all_scenes"]) for r in rs)
        versus.append(f"p = {p_value(fisher_exact_test(solved, n, *PAPER_SOLVED_RUNS))}")
        tested = [r for r in rs if r["test2_success_pct"] != ""]
        top2 = max(tested, key=lambda r: r["test2_success_pct"], default=None)
        test2 = "—" if top2 is None else f"{top2['test2_success_pct']:.1f} % ({top2['test1_agent']}; Test II in {len(tested)} of {n} runs)"
        lines.append(f"| {name} | {n} | {', '.join(map(str, gens))} | {' | '.join(cells)} | {max(best):.1f} %, "
                     f"{statistics.median(best):.1f} % | {test2} | {' | '.join(versus)} |")
    (args.out / "readings.md").write_text("\n".join(lines) + "\n")
    print("\n".join(md) + "\n\n" + "\n".join(lines))


if __name__ == "__main__":
    main()
