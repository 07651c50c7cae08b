"""Runs of two readings on the same seeds, judged run against run: pairs the rows of a
summarise_test1.py runs.csv by seed, and for each variant against the baseline counts the seeds
whose best Test I agent scores higher, lower or the same (the exact sign test on the untied
ones), and the seeds that solve all three scenes in both, in one only or in neither (McNemar's
exact test on the discordant ones), and where the file has summarise_test1.py's ``escaped``
column the same pairing of the runs that escape the blind driver, and where it has the three
``test1_sceneN_pct`` columns the same sign test on each best agent's worst scene (the scene
that decides whether a run solves all three); with ``--reach PCT``, how many
of the paired seeds' best Test I agents reach PCT % on each side (counts with 95 % Wilson
intervals). Runs on the same seed start from the same population and face the same evolution
roads, so where only a setting differs the pairing removes the seed's own luck from the
comparison.

    C=docs/results/colour-spaces
    python experiments/paired_test1.py $C/summary/runs.csv --baseline high-contrast
    python experiments/paired_test1.py docs/results/reliable-0.6/summary/runs.csv --baseline reliable --reach 90

Seeds that only one side has are listed and left out of the counts. Exit status 0.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

from roadevo.evaluation.outcomes import format_p_value, sign_test, wilson_interval

RUNS_COLUMNS = ("variant", "seed", "test1_agent", "test1_success_pct", "solves_all_scenes")
SCENE_COLUMNS = ("test1_scene1_pct", "test1_scene2_pct", "test1_scene3_pct")


def runs_by_variant(runs_csv: Path) -> dict[str, dict[int, dict]]:
    """Variant -> seed -> {agent, pct, solves, escaped, worst} from summarise_test1.py's runs.csv
    (escaped and worst are None where the file lacks their columns); a run without a Test I
    (empty test1_agent) is left out."""
    if not runs_csv.is_file():
        raise SystemExit(f"{runs_csv}: no such file (expected experiments/summarise_test1.py's runs.csv)")
    variants: dict[str, dict[int, dict]] = {}
    with open(runs_csv, newline="") as f:
        reader = csv.DictReader(f)
        missing = [c for c in RUNS_COLUMNS if c not in (reader.fieldnames or ())]
        if missing:
            raise SystemExit(f"{runs_csv}: no column {', '.join(missing)} (expected summarise_test1.py's runs.csv)")
        for line, row in enumerate(reader, start=2):
            if not row["test1_agent"]:
                continue
            try:
                seed, pct = int(row["seed"]), float(row["test1_success_pct"])
                solves = {"0": False, "1": True}[row["solves_all_scenes"]]
            except (ValueError, KeyError):
                raise SystemExit(f"{runs_csv}, line {line}: expected an integer seed, a test1_success_pct "
                                 f"and a solves_all_scenes of 0 or 1, got {row}") from None
            runs = variants.setdefault(row["variant"], {})
            if seed in runs:
                raise SystemExit(f"{runs_csv}, line {line}: variant {row['variant']} has seed {seed} twice "
                                 f"({runs[seed]['agent']} and {row['test1_agent']})")
            escaped = row.get("escaped")
            if escaped not in (None, "0", "1"):
                raise SystemExit(f"{runs_csv}, line {line}: expected an escaped of 0 or 1, got {escaped!r}")
            worst = None
            if all(c in row for c in SCENE_COLUMNS):
                try:
                    worst = min(float(row[c]) for c in SCENE_COLUMNS)
                except ValueError:
                    raise SystemExit(f"{runs_csv}, line {line}: expected a percentage in each of "
                                     f"{', '.join(SCENE_COLUMNS)}, got {[row[c] for c in SCENE_COLUMNS]}") from None
            runs[seed] = {"agent": row["test1_agent"], "pct": pct, "solves": solves,
                          "escaped": None if escaped is None else escaped == "1", "worst": worst}
    return variants


def compare(baseline: dict[int, dict], other: dict[int, dict], reach_pct: float | None = None) -> dict:
    """The paired counts of ``other`` against ``baseline`` over their shared seeds; with
    ``reach_pct``, also each side's seeds whose best Test I is at least that."""
    shared = sorted(set(baseline) & set(other))
    reached = {} if reach_pct is None else {
        "reach_baseline": sum(baseline[s]["pct"] >= reach_pct for s in shared),
        "reach_other": sum(other[s]["pct"] >= reach_pct for s in shared)}
    higher, lower, tied = _paired_order([(baseline[s]["pct"], other[s]["pct"]) for s in shared])
    solves = _paired_counts("solve", [(baseline[s]["solves"], other[s]["solves"]) for s in shared])
    solves["mcnemar_p"] = solves.pop("solve_mcnemar_p")
    def pairs_of(key: str) -> list[tuple] | None:
        """(baseline, other) of an outcome that only some runs.csv files have, or None where
        any paired run lacks it."""
        if shared and all(side[s][key] is not None for side in (baseline, other) for s in shared):
            return [(baseline[s][key], other[s][key]) for s in shared]
        return None

    escapes = {}
    if (escape_pairs := pairs_of("escaped")) is not None:
        escapes = _paired_counts("escape", escape_pairs)
    worst = {}
    if (worst_pairs := pairs_of("worst")) is not None:
        w_higher, w_lower, w_tied = _paired_order(worst_pairs)
        worst = {"worst_higher": w_higher, "worst_lower": w_lower, "worst_tied": w_tied,
                 "worst_sign_p": sign_test(w_higher, w_lower)}
    return {"seeds": shared, "unpaired": sorted(set(baseline) ^ set(other)),
            "higher": higher, "lower": lower, "tied": tied,
            "sign_p": sign_test(higher, lower), **solves, **escapes, **worst, **reached}


def _paired_order(pairs: list[tuple[float, float]]) -> tuple[int, int, int]:
    """Pairs (baseline, other) counted as other higher, lower, the same."""
    higher = sum(b > a for a, b in pairs)
    lower = sum(b < a for a, b in pairs)
    return higher, lower, len(pairs) - higher - lower


def _paired_counts(name: str, pairs: list[tuple[bool, bool]]) -> dict:
    """Pairs (baseline, other) of one yes/no outcome counted as both, only one side, neither,
    with McNemar's exact test on the discordant pairs, under keys ``NAME_both`` and so on."""
    only_baseline = sum(a and not b for a, b in pairs)
    only_other = sum(b and not a for a, b in pairs)
    both = sum(a and b for a, b in pairs)
    return {f"{name}_both": both, f"{name}_only_baseline": only_baseline, f"{name}_only_other": only_other,
            f"{name}_neither": len(pairs) - both - only_baseline - only_other,
            f"{name}_mcnemar_p": sign_test(only_other, only_baseline)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs_csv", type=Path, help="summarise_test1.py's OUT/runs.csv")
    ap.add_argument("--baseline", required=True, help="the variant the others are paired with")
    ap.add_argument("--variants", nargs="+", help="the variants to compare (default: every other in the file)")
    ap.add_argument("--reach", type=float, metavar="PCT",
                    help="also count the paired seeds whose best Test I agent reaches PCT %% on each side")
    args = ap.parse_args(argv)
    if args.reach is not None and not 0 <= args.reach <= 100:
        ap.error(f"--reach: expected a percentage from 0 to 100, got {args.reach:g}")
    variants = runs_by_variant(args.runs_csv)
    if args.baseline not in variants:
        raise SystemExit(f"{args.runs_csv}: no variant {args.baseline!r} (it has {', '.join(sorted(variants))})")
    names = args.variants or sorted(v for v in variants if v != args.baseline)
    unknown = [v for v in names if v not in variants]
    if unknown:
        raise SystemExit(f"{args.runs_csv}: no variant {', '.join(map(repr, unknown))} (it has {', '.join(sorted(variants))})")
    base = variants[args.baseline]
    for name in names:
        other = variants[name]
        result = compare(base, other, reach_pct=args.reach)
        if not result["seeds"]:
            raise SystemExit(f"{args.runs_csv}: {name} and {args.baseline} share no seed")
        print(f"\n| seed | {args.baseline} | best Test I | solves | {name} | best Test I | solves |")
        print("|---:|---|---:|---|---|---:|---|")
        for s in result["seeds"]:
            a, b = base[s], other[s]
            print(f"| {s} | {a['agent']} | {a['pct']:.1f} % | {'yes' if a['solves'] else 'no'} "
                  f"| {b['agent']} | {b['pct']:.1f} % | {'yes' if b['solves'] else 'no'} |")
        n = len(result["seeds"])
        print(f"\n{name} against {args.baseline} on {n} seed{'s' * (n != 1)}: best Test I higher in "
              f"{result['higher']}, lower in {result['lower']}, the same in {result['tied']} "
              f"(sign test p = {format_p_value(result['sign_p'])}); solve all three scenes in both "
              f"{result['solve_both']}, only {args.baseline} {result['solve_only_baseline']}, only {name} "
              f"{result['solve_only_other']}, neither {result['solve_neither']} "
              f"(McNemar p = {format_p_value(result['mcnemar_p'])})")
        if "escape_both" in result:
            print(f"escape the blind driver in both {result['escape_both']}, only {args.baseline} "
                  f"{result['escape_only_baseline']}, only {name} {result['escape_only_other']}, neither "
                  f"{result['escape_neither']} (McNemar p = {format_p_value(result['escape_mcnemar_p'])})")
        if "worst_higher" in result:
            print(f"best Test I agent's worst scene higher in {result['worst_higher']}, lower in "
                  f"{result['worst_lower']}, the same in {result['worst_tied']} "
                  f"(sign test p = {format_p_value(result['worst_sign_p'])})")
        if args.reach is not None:
            counts = [f"{side} {result[key]} of {n} (95 % {100 * lo:.0f}–{100 * hi:.0f} %)" for side, key in
                      ((args.baseline, "reach_baseline"), (name, "reach_other"))
                      for lo, hi in [wilson_interval(result[key], n)]]
            print(f"best Test I agent at {args.reach:g} % or more: {', '.join(counts)}")
        if result["unpaired"]:
            print(f"left out, on one side only: seeds {', '.join(map(str, result['unpaired']))}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
