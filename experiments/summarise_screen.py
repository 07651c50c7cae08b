"""Summarise a screening of readings (experiments/screen_readings.sh): per reading, how many runs
escaped the blind driver and became road followers (counts of n with 95 % Wilson intervals), and
when; the best-fitness curves of every run; and a copy of each run's config.toml,
generations.csv and best_genomes.npy for the repository.

    python experiments/summarise_screen.py runs/screen --out docs/results/screen

Writes OUT/screen.csv (one row a run), OUT/screen.md (one row a reading), OUT/screen.png and
OUT/runs/READING/seed-S/ (with its checkpoint, so a run continues from there with `roadevo evolve --out OUT/runs/READING/seed-S --resume --generations N`). The rules (BLIND_DRIVER_CEILING, FOLLOWER_FITNESS, ESCAPE_WINDOW) are
those of ``roadevo.evaluation.outcomes``.
"""

from __future__ import annotations

import argparse
import csv
import shutil
import statistics
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from roadevo.evaluation.outcomes import (  # noqa: E402
    BLIND_DRIVER_CEILING, ESCAPE_WINDOW, FOLLOWER_FITNESS, rank_sum_test, run_outcome, running_mean, wilson_interval,
)
from roadevo.evolution.rundir import BEST_GENOMES_FILE, CHECKPOINT_FILE, CONFIG_FILE, GENERATIONS_FILE, read_generations  # noqa: E402


BASELINE = "first"
"""The reading every other is compared with: roadevo's first reading."""


def _runs(root: Path) -> dict[str, list[Path]]:
    out = {}
    for reading in sorted(p for p in root.iterdir() if p.is_dir()):
        runs = sorted((p for p in reading.glob("seed-*") if (p / GENERATIONS_FILE).exists()),
                      key=lambda p: int(p.name.split("-")[1]))
        if runs:
            out[reading.name] = runs
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("root", type=Path, help="the screening's output directory (READING/seed-S inside)")
    ap.add_argument("--out", type=Path, default=Path("docs/results/screen"), help="where the summary goes")
    ap.add_argument("--no-copy", action="store_true", help="summarise only; do not copy the runs' files into OUT/runs")
    ap.add_argument("--generations", type=int, help="only runs that completed this many generations (default: the most common)")
    args = ap.parse_args(argv)
    by_reading = _runs(args.root)
    if not by_reading:
        raise SystemExit(f"{args.root}: no READING/seed-S/{GENERATIONS_FILE} found")
    args.out.mkdir(parents=True, exist_ok=True)
    rows, curves = [], {}
    lengths = [len(read_generations(r)) for runs in by_reading.values() for r in runs]
    want = args.generations or statistics.mode(lengths)
    for reading, runs in by_reading.items():
        for run in runs:
            recs = read_generations(run)
            if len(recs) < want:
                print(f"{run}: {len(recs)} of {want} generations done; left out")
                continue
            recs = recs[:want]
            o = run_outcome(recs)
            rows.append(dict(reading=reading, seed=int(run.name.split("-")[1]), generations=o.generations,
                             escaped=int(o.escaped), escape_generation="" if o.escape_generation is None else o.escape_generation,
                             follower=int(o.follower), final_mean=round(o.final_mean, 2), final_best=round(o.final_best, 2),
                             best_ever=round(max(r["best_fitness"] for r in recs), 2),
                             seconds=round(sum(r["seconds"] for r in recs), 1)))
            curves.setdefault(reading, []).append(running_mean([r["best_fitness"] for r in recs], 20))
            if args.no_copy or run.resolve().is_relative_to(Path("docs").resolve()):
                continue  # a run the repository already holds (e.g. the recorded replication runs)
            dest = args.out / "runs" / reading / run.name
            dest.mkdir(parents=True, exist_ok=True)
            for name in (CONFIG_FILE, GENERATIONS_FILE, BEST_GENOMES_FILE, CHECKPOINT_FILE):  # the checkpoint: resumable from here
                shutil.copy2(run / name, dest / name)
    with open(args.out / "screen.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    lines = [
        f"Screening, {want} generations, the paper's environments; escaped: best fitness over the last "
        f"{ESCAPE_WINDOW} generations > {BLIND_DRIVER_CEILING:g}; follower: best fitness over the last {ESCAPE_WINDOW} "
        f"generations > {FOLLOWER_FITNESS:g}. Intervals: 95 % Wilson.",
        "",
        f"Final best: the best fitness averaged over the last {ESCAPE_WINDOW} generations; against `{BASELINE}`: "
        f"Mann–Whitney U of the reading's final bests against the `{BASELINE}` reading's (U / n1 n2 = the share of "
        f"pairs where this reading's run is ahead) and its exact two-sided p.",
        "",
        "| reading | runs | escaped | 95 % interval | followers | 95 % interval | median escape generation | median final best | "
        f"final best against `{BASELINE}`: U / n1 n2 (p) | best ever |",
        "|---|---:|---:|---|---:|---|---:|---:|---|---:|",
    ]
    baseline = [r["final_best"] for r in rows if r["reading"] == BASELINE]
    for reading in by_reading:
        rs = [r for r in rows if r["reading"] == reading]
        if not rs:
            continue
        n, k, m = len(rs), sum(r["escaped"] for r in rs), sum(r["follower"] for r in rs)
        (elo, ehi), (flo, fhi) = wilson_interval(k, n), wilson_interval(m, n)
        esc = [r["escape_generation"] for r in rs if r["escape_generation"] != ""]
        finals = [r["final_best"] for r in rs]
        if baseline and reading != BASELINE:
            u, p = rank_sum_test(finals, baseline)
            versus = f"{u / (len(finals) * len(baseline)):.2f} ({p:.3f})"
        else:
            versus = "–"
        lines.append(f"| {reading} | {n} | {k} | {elo:.2f}–{ehi:.2f} | {m} | {flo:.2f}–{fhi:.2f} | "
                     f"{statistics.median(esc) if esc else '–'} | {statistics.median(finals):.1f} | {versus} | "
                     f"{max(r['best_ever'] for r in rs):.1f} |")
    (args.out / "screen.md").write_text("\n".join(lines) + "\n")
    fig, axes = plt.subplots(1, len(curves), figsize=(3.2 * len(curves), 3.0), sharey=True, squeeze=False)
    for ax, (reading, cs) in zip(axes[0], curves.items()):
        for c in cs:
            ax.plot(c, lw=0.8, alpha=0.8)
        ax.axhline(BLIND_DRIVER_CEILING, color="k", ls="--", lw=0.8)
        ax.set_title(f"{reading} ({len(cs)} runs)", fontsize=9)
        ax.set_xlabel("generation")
    axes[0][0].set_ylabel("best fitness, 20-gen. mean")
    fig.tight_layout()
    fig.savefig(args.out / "screen.png", dpi=110)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
