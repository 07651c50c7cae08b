"""Compare the variants of one or more screening campaigns with a baseline variant, run by run.

Reads the campaigns' runs.csv (the final one, or the one of ``roadevo campaign ... --so-far``)
and, per variant, sets its runs against the baseline's: escapes and road followers (counts,
Fisher's exact test), each run's best Test I success (median, Mann–Whitney U / n1 n2 and its
exact p), the runs that solve all three scenes, the median number of flat generations
(fitness standard deviation < 0.5: the whole population scores alike; variants.csv also has
their range, the first flat generation and the highest best fitness), and the evolution's
hours: a run's median, and all runs' hours over the runs that solve all three scenes (the
cost of one solving run), and the median hours of a run's Test I and II (where their
postevaluation.json record them). Every variant is compared with the same
baseline, so the p-values are many comparisons: read them as a ranking for what to promote to
full runs, not as results. Writes OUT/variants.md, OUT/variants.csv and OUT/variants.png (each
run's best Test I, a dot per run), and OUT/road_types.md / .csv: per variant, the mean over its
runs of the best Test I agent's success on each road type and start heading (the rows of
Figure 4, from each run's ``test1/figure4.csv``). A variant that shares seeds with the
baseline is also compared pair by pair (OUT/paired.md / .csv): the same seed gives the same
first population and roads, so the pairs that disagree carry the difference: runs solving all
three scenes (McNemar's exact test) and the best Test I (the sign test).

    roadevo campaign experiments/reliable-screen.campaign.toml --out docs/results/reliable-screen --so-far
    roadevo campaign experiments/test-like-screen.campaign.toml --out docs/results/test-like-screen --so-far
    python experiments/compare_screen_variants.py docs/results/reliable-screen/so-far/runs.csv \\
        docs/results/test-like-screen/so-far/runs.csv --baseline lab --out docs/results/screens-500

A configuration run by two campaigns under one variant name is joined with ``--pool``, and
``--seeds`` keeps a subset of the runs (to recompute a table written when a campaign held fewer).
"""

from __future__ import annotations

import argparse
import csv
import json
import statistics
from pathlib import Path

import numpy as np

from roadevo.analysis.postevaluation_files import FIGURE4_CSV, POSTEVALUATION_JSON
from roadevo.campaigns.campaign import parse_seed_list
from roadevo.campaigns.runs_csv import RunsCsvRow, read_runs_csv
from roadevo.campaigns.post_steps import TEST1_DIR, TEST2_DIR
from roadevo.errors import RunsCsvError
from roadevo.evaluation.outcomes import fisher_exact_test, format_p_value, rank_sum_test, sign_test, wilson_interval
from roadevo.evolution.rundir import GENERATIONS_FILE, read_generations
from roadevo.optim.restarts import FLAT_STD


def read_runs(paths: list[Path], pool: bool = False, seeds: set[int] | None = None) -> dict[str, list[RunsCsvRow]]:
    """Runs by variant, in file order. A variant found in two files is refused (two campaigns
    may give one name to different configurations) unless ``pool``, where its runs are joined
    and a seed found twice is refused instead. With ``seeds``, only those seeds' runs are read."""
    variants: dict[str, list[RunsCsvRow]] = {}
    seen: dict[str, Path] = {}
    seen_runs: dict[tuple[str, int], Path] = {}
    for path in paths:
        try:
            rows = read_runs_csv(path)
        except RunsCsvError as e:
            raise SystemExit(str(e)) from None
        for row in rows:
            v = row.variant
            if seeds is not None and row.seed not in seeds:
                continue
            if not pool and v in seen and seen[v] != path:
                raise SystemExit(f"{path}: variant {v!r} is also in {seen[v]}: give each variant once, "
                                 "or --pool to join its runs")
            if (v, row.seed) in seen_runs:
                raise SystemExit(f"{path}: the run of variant {v!r} with seed {row.seed} is also in "
                                 f"{seen_runs[v, row.seed]}: give each run once")
            seen[v] = path
            seen_runs[v, row.seed] = path
            variants.setdefault(v, []).append(row)
    return variants


def parse_seeds(text: str) -> set[int]:
    """Seeds as written on the command line: numbers and inclusive ranges, comma-separated
    (``201-210,213``; :func:`roadevo.campaigns.campaign.parse_seed_list`)."""
    try:
        return set(parse_seed_list(text))
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def test1_pct(row: RunsCsvRow) -> float | None:
    """The run's best Test I success, rounded to 3 decimals: runs.csv files write it with 6 or
    17 significant digits (a campaign's, or summarise_test1's), and 1.33333 and
    1.3333333333333335 are one tie for the rank test (successes of 225 trials differ by 0.44)."""
    return None if row.test1_success_pct is None else round(row.test1_success_pct, 3)


def flat_generation_numbers(row: RunsCsvRow) -> list[int] | None:
    """The run's generations with a flat population (None without a readable run directory)."""
    if row.run_dir is None or not (row.run_dir / GENERATIONS_FILE).exists():
        return None
    return [r["generation"] for r in read_generations(row.run_dir) if r["std_fitness"] < FLAT_STD]


def flat_generations(row: RunsCsvRow) -> int | None:
    """How many of the run's generations have a flat population (None without a run directory)."""
    numbers = flat_generation_numbers(row)
    return None if numbers is None else len(numbers)


def evolution_hours(row: RunsCsvRow) -> float | None:
    """The run's evolution time: the sum of its generations' wall-clock seconds, in hours (None
    without a readable run directory). Runs share the machine with others, so read it as the
    cost of a run on one busy core, not as a speed."""
    if row.run_dir is None or not (row.run_dir / GENERATIONS_FILE).exists():
        return None
    return sum(r["seconds"] for r in read_generations(row.run_dir)) / 3600


def test_hours(row: RunsCsvRow) -> float | None:
    """The wall-clock hours of the run's Test I and Test II together, as their
    ``postevaluation.json`` record them (None where either is missing or, made before roadevo
    recorded it, has no ``seconds``)."""
    if row.run_dir is None:
        return None
    seconds = []
    for test in (TEST1_DIR, TEST2_DIR):
        path = row.run_dir / test / POSTEVALUATION_JSON
        if not path.exists():
            return None
        seconds.append(json.loads(path.read_text()).get("seconds"))
    return None if None in seconds else sum(seconds) / 3600


def count(rows: list[RunsCsvRow], outcome: str) -> int:
    """How many of ``rows`` have ``outcome`` (a yes/no field of the row; unknown counts as no)."""
    return sum(bool(getattr(r, outcome)) for r in rows)


def compare(variants: dict[str, list[RunsCsvRow]], baseline: str) -> list[dict]:
    if baseline not in variants:
        raise SystemExit(f"no runs of the baseline variant {baseline!r} (have: {', '.join(variants)})")
    base = variants[baseline]
    base_t1 = [x for x in map(test1_pct, base) if x is not None]
    out = []
    for name, rows in variants.items():
        n = len(rows)
        t1 = [x for x in map(test1_pct, rows) if x is not None]
        esc, fol = count(rows, "escaped"), count(rows, "follower")
        solved = count(rows, "solves_all_scenes")
        flat_numbers = [x for x in map(flat_generation_numbers, rows) if x is not None]
        flat = [len(x) for x in flat_numbers]
        first_flat = [x[0] for x in flat_numbers if x]
        hours = [x for x in map(evolution_hours, rows) if x is not None]
        tests = [x for x in map(test_hours, rows) if x is not None]
        row = {"variant": name, "runs": n, "escaped": esc, "followers": fol, "tested": len(t1), "solved": solved,
               "test1_median": statistics.median(t1) if t1 else float("nan"), "test1_max": max(t1) if t1 else float("nan"),
               "flat_generations_median": statistics.median(flat) if flat else float("nan"),
               "runs_with_flat_generations": sum(x > 0 for x in flat),
               "flat_generations_min": min(flat) if flat else float("nan"),
               "flat_generations_max": max(flat) if flat else float("nan"),
               "first_flat_generation_min": min(first_flat) if first_flat else float("nan"),
               "first_flat_generation_max": max(first_flat) if first_flat else float("nan"),
               "best_fitness_max": max(float(r.columns["best_fitness"]) for r in rows) if all("best_fitness" in r.columns for r in rows) else float("nan"),
               "evolution_hours_median": statistics.median(hours) if hours else float("nan"),
               # every run's hours, failures included, over the runs that solve all three scenes
               "evolution_hours_per_solving_run": sum(hours) / solved if hours and solved and len(hours) == n else float("nan"),
               "test_hours_median": statistics.median(tests) if tests else float("nan"),
               "seeds": " ".join(str(r.seed) for r in rows)}
        lo, hi = wilson_interval(solved, len(t1))
        row.update({"solved_lo": 100 * lo, "solved_hi": 100 * hi})
        if name != baseline:
            row["escaped_p"] = fisher_exact_test(esc, n, count(base, "escaped"), len(base))
            row["followers_p"] = fisher_exact_test(fol, n, count(base, "follower"), len(base))
            if t1 and base_t1:
                u, p = rank_sum_test(t1, base_t1)
                row.update({"test1_u": u / (len(t1) * len(base_t1)), "test1_p": p})
        out.append(row)
    return out


def paired(variants: dict[str, list[RunsCsvRow]], baseline: str) -> list[dict]:
    """Per variant sharing seeds with the baseline: its runs against the baseline's of the same seed."""
    base = {r.seed: r for r in variants[baseline]}
    out = []
    for name, rows in variants.items():
        pairs = [(r, base[r.seed]) for r in rows if name != baseline and r.seed in base]
        if not pairs:
            continue
        solves = [(int(a.solves_all_scenes), int(b.solves_all_scenes)) for a, b in pairs
                  if a.solves_all_scenes is not None and b.solves_all_scenes is not None]
        scores = [(test1_pct(a), test1_pct(b)) for a, b in pairs if test1_pct(a) is not None and test1_pct(b) is not None]
        only_variant, only_baseline = sum(a > b for a, b in solves), sum(a < b for a, b in solves)
        higher, lower = sum(a > b for a, b in scores), sum(a < b for a, b in scores)
        out.append({"variant": name, "baseline": baseline, "pairs": len(pairs), "solve_pairs": len(solves),
                    "both_solve": sum(a and b for a, b in solves), "only_variant_solves": only_variant,
                    "only_baseline_solves": only_baseline, "neither_solves": sum(not a and not b for a, b in solves),
                    "solves_p": sign_test(only_variant, only_baseline), "test1_pairs": len(scores),
                    "test1_higher": higher, "test1_lower": lower, "test1_ties": len(scores) - higher - lower,
                    "test1_difference_median": statistics.median(a - b for a, b in scores) if scores else float("nan"),
                    "test1_p": sign_test(higher, lower),
                    "seeds": " ".join(str(a.seed) for a, _ in pairs)})
    return out


def paired_markdown(rows: list[dict]) -> str:
    lines = ["| variant | vs | pairs (same seed) | solve all three scenes: both, only the variant, only the baseline, neither "
             "(McNemar exact p) | best Test I: variant higher, lower, tied (sign test p) | median difference, points |",
             "|---|---|---:|---|---|---:|"]
    for r in rows:
        lines.append(f"| {r['variant']} | {r['baseline']} | {r['pairs']} | {r['both_solve']}, {r['only_variant_solves']}, "
                     f"{r['only_baseline_solves']}, {r['neither_solves']} (p = {format_p_value(r['solves_p'], 3)}) | "
                     f"{r['test1_higher']}, {r['test1_lower']}, {r['test1_ties']} (p = {format_p_value(r['test1_p'], 3)}) | "
                     f"{r['test1_difference_median']:+.1f} |")
    return "\n".join(lines) + "\n"


def markdown(rows: list[dict], baseline: str) -> str:
    f = lambda v, d=1: "—" if v is None or v != v else f"{v:.{d}f}"  # noqa: E731
    pv = lambda v, d: f(v, d) if v is None or v != v else format_p_value(v, d)  # noqa: E731
    lines = [f"| variant | runs | escaped (vs {baseline}: Fisher p) | road followers (p) | solve all three scenes [95 %] | "
             f"runs' best Test I: median, max, % | vs {baseline}: U/n1n2, p | flat generations (median) | "
             f"evolution hours: a run (median), per solving run | Test I + II hours (median) |",
             "|---|---:|---|---|---|---|---|---:|---|---:|"]
    for r in rows:
        vs = r["variant"] == baseline
        esc_p = "" if vs else f" (p = {pv(r['escaped_p'], 2)})"
        fol_p = "" if vs else f" (p = {pv(r['followers_p'], 2)})"
        t1_vs = "baseline" if vs else f"{f(r.get('test1_u'), 2)}, p = {pv(r.get('test1_p'), 3)}"
        lines.append(f"| {r['variant']} | {r['runs']} | {r['escaped']} of {r['runs']}{esc_p} | {r['followers']} of {r['runs']}{fol_p} | "
                     f"{r['solved']} of {r['tested']} [{f(r['solved_lo'], 0)}–{f(r['solved_hi'], 0)} %] | "
                     f"{f(r['test1_median'])}, {f(r['test1_max'])} | {t1_vs} | {f(r['flat_generations_median'], 0)} | "
                     f"{f(r['evolution_hours_median'], 2)}, {f(r['evolution_hours_per_solving_run'], 2)} | "
                     f"{f(r['test_hours_median'], 2)} |")
    return "\n".join(lines) + "\n"


def figure(variants: dict[str, list[RunsCsvRow]], baseline: str, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(variants)
    fig, ax = plt.subplots(figsize=(1.2 * len(names) + 2, 3.6))
    rng = np.random.default_rng(0)  # horizontal jitter only, so that equal values stay visible
    for k, name in enumerate(names):
        t1 = [x for x in map(test1_pct, variants[name]) if x is not None]
        ax.plot(k + rng.uniform(-0.15, 0.15, len(t1)), t1, "o", color="k" if name == baseline else f"C{k % 10}", alpha=0.8)
        if t1:
            ax.hlines(statistics.median(t1), k - 0.3, k + 0.3, color="grey")
    ax.axhline(50, color="grey", ls=":", lw=1)
    ax.set_xticks(range(len(names)), names, rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("run's best Test I success, %")
    ax.set_ylim(0, 100)
    ax.set_title("Each run's best Test I agent (a dot a run; bar: median)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def road_type_success(variants: dict[str, list[RunsCsvRow]]) -> list[dict]:
    """Per variant and Figure 4 category (road type, start heading): the mean over its runs of
    the best Test I agent's success %, and how many runs it is over (runs without Test I, or
    without a readable run directory, are left out)."""
    out = []
    for name, rows in variants.items():
        by_category: dict[tuple[str, str], list[float]] = {}
        for row in rows:
            path = None if row.run_dir is None else row.run_dir / TEST1_DIR / FIGURE4_CSV
            if not row.tested or path is None or not path.exists():
                continue
            with open(path, newline="") as f:
                for r in csv.DictReader(f):
                    if r["agent"] == row.test1_agent and r["factor"] != "scene":
                        by_category.setdefault((r["factor"], r["category"]), []).append(float(r["success_pct"]))
        for (factor, category), pcts in by_category.items():
            out.append({"variant": name, "factor": factor, "category": category, "runs": len(pcts),
                        "mean_success_pct": statistics.mean(pcts)})
    return out


def road_type_markdown(rows: list[dict]) -> str:
    categories = list(dict.fromkeys((r["factor"], r["category"]) for r in rows))
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    cell = {(r["variant"], r["factor"], r["category"]): r for r in rows}
    lines = ["| variant | runs | " + " | ".join(c for _, c in categories) + " |",
             "|---|---:|" + "---:|" * len(categories)]
    for v in variants:
        runs = max(cell[k]["runs"] for k in cell if k[0] == v)
        values = [cell.get((v, f, c)) for f, c in categories]
        lines.append(f"| {v} | {runs} | " + " | ".join("—" if x is None else f"{x['mean_success_pct']:.1f}" for x in values) + " |")
    return "\n".join(lines) + "\n"


def write_csv(path: Path, rows: list[dict], columns: list[str] | None = None) -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns or list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs_csv", type=Path, nargs="+", help="runs.csv of a campaign (or of its so-far/)")
    p.add_argument("--baseline", default="lab", help="the variant every other is compared with (default: lab)")
    p.add_argument("--out", type=Path, required=True, help="folder for variants.md, variants.csv, variants.png")
    p.add_argument("--pool", action="store_true",
                   help="join the runs of a variant found in several files (two campaigns of one configuration); "
                        "without it such a variant is refused")
    p.add_argument("--seeds", type=parse_seeds, metavar="SEEDS",
                   help="only these seeds' runs, e.g. 211-220 or 201,203,211-220 (default: every run)")
    a = p.parse_args(argv)
    for path in a.runs_csv:
        if not path.exists():
            raise SystemExit(f"{path}: no such runs.csv")
    variants = read_runs(a.runs_csv, pool=a.pool, seeds=a.seeds)
    rows = compare(variants, a.baseline)
    a.out.mkdir(parents=True, exist_ok=True)
    columns = list(dict.fromkeys(k for r in rows for k in r))
    write_csv(a.out / "variants.csv", rows, columns)
    (a.out / "variants.md").write_text(markdown(rows, a.baseline))
    figure(variants, a.baseline, a.out / "variants.png")
    by_road = road_type_success(variants)
    if by_road:
        write_csv(a.out / "road_types.csv", by_road)
        (a.out / "road_types.md").write_text(road_type_markdown(by_road))
    pairs = paired(variants, a.baseline)
    if pairs:
        write_csv(a.out / "paired.csv", pairs)
        (a.out / "paired.md").write_text(paired_markdown(pairs))
    print((a.out / "variants.md").read_text(), end="")
    if pairs:
        print("\n" + (a.out / "paired.md").read_text(), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
