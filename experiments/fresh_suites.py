"""Test I on fresh suites: each run's best Test I agent, chosen on the default suite (seed 2013)
as the best of its run's 100, scored again on suites of the same design whose random roads and
noise are drawn anew (``roadevo test1 --suite-seed``). Chosen as the best of 100 on one suite,
an agent's score there carries that suite's luck as well as its skill; on suites it was not
chosen on, it carries only its skill. This measures how much of each reported best score, and
of each count of runs that solve all three scenes, is the default suite's draw.

Fixed before it ran (thirty-second session), over every run of the overview table
(``docs/results/overview/runs.csv``, one group per reading or configuration) and the fresh
suites 2014, 2015 and 2016 (675 trials an agent, 225 a scene):

1. per group, the runs that solve all three scenes on the fresh suites (each scene's success at
   least 50 % of its 225 fresh trials), with a 95 % Wilson interval, against the count on the
   default suite; McNemar's exact test on the runs that change;
2. per group, the median change of the best agent's success (fresh minus default suite), and
   the sign test over its runs;
3. the fresh scores of the agents the results name as best: 204-2948 (escape-blend), 210-2190
   (reliable-0.6), 214-3901 and 207-2767 (reliable), 208-1972 (worst-scene-late), 221-1996
   (high-contrast, the default) and 113-1214 (lab).

The issue's rule stays Test I on its one suite, as the paper's; these numbers say how far the
rule's verdicts and the best scores hold on other draws of the same test.

    python experiments/fresh_suites.py docs/results/overview/runs.csv --out docs/results/fresh-suites

Writes OUT/runs.csv (a row per run: both suites' success, by scene, both verdicts and each fresh
suite's alone),
OUT/fresh-suites.md (the three measures) and OUT/fresh-suites.png (each run's best agent, the
default suite against the fresh ones); the trials go to OUT/trials/GROUP/suite-SEED/ (the files
of ``roadevo test1``; a group and suite already there is not run again; the trials CSVs are not
committed, the command makes them again bit for bit). Exit status 0.
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

from roadevo.analysis import tables
from roadevo.analysis.postevaluation_files import POSTEVALUATION_JSON, TEST1_CSV, run_test1
from roadevo.campaigns.runs_csv import SCENE_COLUMNS, RunsCsvRow, read_runs_csv, run_dir_column
from roadevo.errors import RunsCsvError
from roadevo.evaluation.outcomes import SOLVED_PCT, format_p_value, sign_test, solves_all_scenes, wilson_interval
from roadevo.evaluation.postevaluation import DEFAULT_SUITE_SEED, TEST1_SCENES, test1_suite

FRESH_SEEDS = (2014, 2015, 2016)
NAMED_AGENTS = {"escape-blend": "204-2948", "reliable-0.6": "210-2190", "reliable-211-220": "214-3901",
                "reliable-201-210": "207-2767", "worst-scene-late": "208-1972", "high-contrast": "221-1996",
                "lab": "113-1214"}
"""Measure 3: the agents docs/results.md names as best, by the group whose run evolved them."""
OUT_COLUMNS = ("group", "seed", "agent", "run_dir", "default_pct", "default_scene1_pct", "default_scene2_pct",
               "default_scene3_pct", "default_solves", "fresh_trials", "fresh_pct", "fresh_scene1_pct",
               "fresh_scene2_pct", "fresh_scene3_pct", "fresh_solves")


def read_runs(runs_csv: Path) -> dict[str, list[RunsCsvRow]]:
    """Group -> its runs with a Test I agent, from summarise_test1.py's runs.csv; each needs its
    scene columns and its run folder."""
    try:
        rows = read_runs_csv(runs_csv, tested_only=True)
    except RunsCsvError as e:
        raise SystemExit(str(e)) from None
    groups: dict[str, list[RunsCsvRow]] = {}
    for row in rows:
        if row.test1_scene_pct is None or row.run_dir is None:
            raise SystemExit(f"{row.where}: expected the columns run_dir and {', '.join(SCENE_COLUMNS)} "
                             "(summarise_test1.py's runs.csv)")
        if not row.run_dir.is_dir():
            raise SystemExit(f"{row.where}: {row.run_dir}: no such run directory")
        groups.setdefault(row.variant, []).append(row)
    return groups


def fresh_trials(group: str, runs: list[RunsCsvRow], seeds: tuple[int, ...], trials_dir: Path) -> dict[int, list[dict]]:
    """Suite seed -> Test I rows of the group's best agents on that fresh suite (run once per
    group and suite; a suite whose postevaluation.json names the same agents is read back)."""
    specs = [f"{r.run_dir}:{r.test1_generation}" for r in runs]
    rows = {}
    for seed in seeds:
        out = trials_dir / group / f"suite-{seed}"
        done = out / POSTEVALUATION_JSON
        if done.is_file() and (out / TEST1_CSV).is_file():  # a clone holds no trials: they are run again, the same bits
            saved = json.loads(done.read_text())
            same = (saved.get("suite_seed") == seed
                    and [(a["run"], a["generation"]) for a in saved["agents"]] == [(str(r.run_dir), r.test1_generation) for r in runs])
            if not same:
                raise SystemExit(f"{done}: another test is there (other agents or suite); move it aside or choose another --out")
        else:
            run_test1(specs, 1, out, quiet=True, suite_seed=seed)
        rows[seed] = tables.read_trials_csv(out / TEST1_CSV, required=("agent", "scene", "success"))
    return rows


def scene_success(trials: list[dict]) -> dict[int, float]:
    """Success % of ``trials`` by colour scene."""
    return {s: 100.0 * statistics.fmean(float(r["success"]) for r in trials if int(r["scene"]) == s) for s in TEST1_SCENES}


def measure(groups: dict[str, list[RunsCsvRow]], seeds: tuple[int, ...], trials_dir: Path, quiet: bool = False) -> list[dict]:
    """OUT_COLUMNS rows: each run's best agent on the default suite and on the fresh ones (its
    run_dir relative to ``trials_dir``'s parent, the output directory, as runs.csv files record it)."""
    per_agent = len(test1_suite()) * len(seeds)
    out = []
    for group, runs in groups.items():
        if not quiet:
            print(f"{group}: {len(runs)} agents on suites {', '.join(map(str, seeds))}", flush=True)
        by_suite = fresh_trials(group, runs, seeds, trials_dir)
        for run in runs:
            suites = {seed: [r for r in rows if r["agent"] == run.test1_agent] for seed, rows in by_suite.items()}
            mine = [r for seed in seeds for r in suites[seed]]
            if len(mine) != per_agent:
                raise SystemExit(f"{trials_dir / group}: {len(mine)} trials of {run.test1_agent}, expected {per_agent}")
            scenes = scene_success(mine)
            out.append({"group": group, "seed": run.seed, "agent": run.test1_agent,
                        "run_dir": run_dir_column(run.run_dir, table_dir=trials_dir.parent),
                        "default_pct": run.test1_success_pct,
                        **{f"default_scene{s}_pct": run.test1_scene_pct[s] for s in TEST1_SCENES},
                        "default_solves": int(run.solves_all_scenes), "fresh_trials": len(mine),
                        "fresh_pct": 100.0 * statistics.fmean(float(r["success"]) for r in mine),
                        **{f"fresh_scene{s}_pct": scenes[s] for s in TEST1_SCENES},
                        "fresh_solves": int(solves_all_scenes(scenes)),
                        **{f"solves_suite_{seed}": int(solves_all_scenes(scene_success(suites[seed]))) for seed in seeds}})
    return out


def group_summary(rows: list[dict]) -> dict:
    """Measures 1 and 2 of one group's rows."""
    n = len(rows)
    default = sum(r["default_solves"] for r in rows)
    fresh = sum(r["fresh_solves"] for r in rows)
    lost = sum(r["default_solves"] and not r["fresh_solves"] for r in rows)
    gained = sum(r["fresh_solves"] and not r["default_solves"] for r in rows)
    changes = [r["fresh_pct"] - r["default_pct"] for r in rows]
    up, down = sum(c > 0 for c in changes), sum(c < 0 for c in changes)
    return {"runs": n, "default_solves": default, "fresh_solves": fresh, "fresh_interval": wilson_interval(fresh, n),
            "lost": lost, "gained": gained, "mcnemar_p": sign_test(lost, gained),
            "median_change": statistics.median(changes), "up": up, "down": down, "sign_p": sign_test(up, down),
            "default_best": max(r["default_pct"] for r in rows), "fresh_best": max(r["fresh_pct"] for r in rows)}


def markdown(rows: list[dict], seeds: tuple[int, ...]) -> str:
    groups: dict[str, list[dict]] = {}
    for r in rows:
        groups.setdefault(r["group"], []).append(r)
    trials = len(test1_suite())
    lines = [f"Each run's best Test I agent (chosen on the default suite, {DEFAULT_SUITE_SEED}) on the fresh suites "
             f"{', '.join(map(str, seeds))} ({trials * len(seeds)} trials, {trials // len(TEST1_SCENES) * len(seeds)} a scene); a run solves "
             f"all three scenes when its agent succeeds in at least {SOLVED_PCT:g} % of each scene's trials.", "",
             "| group | runs | solve all three: default suite | fresh suites (95 %) | lost, gained (McNemar p) "
             "| best agent's success, fresh − default: median (higher, lower; sign test p) | best: default, fresh |",
             "| --- | ---: | ---: | --- | --- | --- | --- |"]
    for group, mine in groups.items():
        s = group_summary(mine)
        lo, hi = s["fresh_interval"]
        lines.append(f"| {group} | {s['runs']} | {s['default_solves']} | {s['fresh_solves']} ({lo:.2f}–{hi:.2f}) "
                     f"| {s['lost']}, {s['gained']} (p = {format_p_value(s['mcnemar_p'])}) "
                     f"| {s['median_change']:+.1f} points ({s['up']}, {s['down']}; p = {format_p_value(s['sign_p'])}) "
                     f"| {s['default_best']:.1f} %, {s['fresh_best']:.1f} % |")
    lines += ["", "Not fixed in advance: the runs that solve all three scenes on each suite alone (75 trials a scene, "
              "as on the default suite), which shows how far one suite's count moves with its draw:", "",
              f"| group | runs | {DEFAULT_SUITE_SEED} (default) | " + " | ".join(map(str, seeds)) + " |",
              "| --- | ---: | ---: | " + " | ".join("---:" for _ in seeds) + " |"]
    for group, mine in groups.items():
        lines.append(f"| {group} | {len(mine)} | {sum(r['default_solves'] for r in mine)} | "
                     + " | ".join(str(sum(r[f"solves_suite_{seed}"] for r in mine)) for seed in seeds) + " |")
    lines += ["", "The agents the results name as best:", "",
              "| group | agent | default suite: all, by scene | fresh suites: all, by scene | solves: default, fresh |",
              "| --- | --- | --- | --- | --- |"]
    for group, agent in NAMED_AGENTS.items():
        for r in groups.get(group, []):
            if r["agent"] == agent:
                d = " / ".join(f"{r[f'default_scene{s}_pct']:.1f}" for s in TEST1_SCENES)
                f = " / ".join(f"{r[f'fresh_scene{s}_pct']:.1f}" for s in TEST1_SCENES)
                yes = {0: "no", 1: "yes"}
                lines.append(f"| {group} | {agent} | {r['default_pct']:.1f} % ({d}) | {r['fresh_pct']:.1f} % ({f}) "
                             f"| {yes[r['default_solves']]}, {yes[r['fresh_solves']]} |")
    return "\n".join(lines) + "\n"


def figure(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 6.0))
    colours = plt.get_cmap("tab20").colors
    for k, group in enumerate(dict.fromkeys(r["group"] for r in rows)):
        mine = [r for r in rows if r["group"] == group]
        ax.scatter([r["default_pct"] for r in mine], [r["fresh_pct"] for r in mine], s=16, label=group,
                   color=colours[(2 * k) % 20 + (k // 10) % 2], marker="os^D"[(k // 5) % 4])
    ax.plot([0, 100], [0, 100], color="grey", lw=0.8)
    ax.set(xlim=(0, 100), ylim=(0, 100), xlabel="best agent's Test I success, default suite (%)",
           ylabel="the same agent on the fresh suites (%)", title="Each run's best Test I agent on fresh suites")
    ax.legend(fontsize=6, ncol=2, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("runs_csv", type=Path, help="experiments/summarise_test1.py's runs.csv")
    p.add_argument("--seeds", type=int, nargs="+", default=list(FRESH_SEEDS),
                   help=f"the fresh suites' seeds (default: {' '.join(map(str, FRESH_SEEDS))}); not the default {DEFAULT_SUITE_SEED}")
    p.add_argument("--groups", nargs="+", help="only these groups (default: all)")
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument("--quiet", action="store_true")
    args = p.parse_args(argv)
    seeds = tuple(args.seeds)
    if DEFAULT_SUITE_SEED in seeds or len(set(seeds)) != len(seeds):
        raise SystemExit(f"--seeds {' '.join(map(str, seeds))}: expected distinct seeds other than the default suite's "
                         f"{DEFAULT_SUITE_SEED}")
    groups = read_runs(args.runs_csv)
    if args.groups:
        unknown = sorted(set(args.groups) - set(groups))
        if unknown:
            raise SystemExit(f"{args.runs_csv}: no group {', '.join(unknown)} (it has {', '.join(groups)})")
        groups = {g: groups[g] for g in args.groups}
    args.out.mkdir(parents=True, exist_ok=True)
    rows = measure(groups, seeds, args.out / "trials", args.quiet)
    tables.write_dicts(args.out / "runs.csv", rows, OUT_COLUMNS + tuple(f"solves_suite_{seed}" for seed in seeds))
    text = markdown(rows, seeds)
    (args.out / "fresh-suites.md").write_text(text)
    figure(rows, args.out / "fresh-suites.png")
    if not args.quiet:
        print(text, end="")
        print(f"wrote {args.out / 'runs.csv'}, {args.out / 'fresh-suites.md'}, {args.out / 'fresh-suites.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
