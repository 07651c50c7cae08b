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
from pathlib import Path

from roadevo.campaigns.runs_csv import RunsCsvRow, read_runs_csv
from roadevo.errors import RunsCsvError
from roadevo.evaluation.outcomes import format_p_value, sign_test, wilson_interval

def runs_by_variant(runs_csv: Path) -> dict[str, dict[int, RunsCsvRow]]:
    """Variant -> seed -> its row of summarise_test1.py's runs.csv (``escaped`` and
    ``worst_scene_pct`` are None where the file lacks their columns); a run without a Test I
    (empty test1_agent) is left out."""
    try:
        rows = read_runs_csv(runs_csv, tested_only=True)
    except RunsCsvError as e:
        raise SystemExit(str(e)) from None
    variants: dict[str, dict[int, RunsCsvRow]] = {}
    for row in rows:
        variants.setdefault(row.variant, {})[row.seed] = row
    return variants


def compare(baseline: dict[int, RunsCsvRow], other: dict[int, RunsCsvRow], reach_pct: float | None = None) -> dict:
    """The paired counts of ``other`` against ``baseline`` over their shared seeds; with
    ``reach_pct``, also each side's seeds whose best Test I is at least that."""
    shared = sorted(set(baseline) & set(other))
    reached = {} if reach_pct is None else {
        "reach_baseline": sum(baseline[s].test1_success_pct >= reach_pct for s in shared),
        "reach_other": sum(other[s].test1_success_pct >= reach_pct for s in shared)}
    higher, lower, tied = _paired_order([(baseline[s].test1_success_pct, other[s].test1_success_pct) for s in shared])
    solves = _paired_counts("solve", [(baseline[s].solves_all_scenes, other[s].solves_all_scenes) for s in shared])
    solves["mcnemar_p"] = solves.pop("solve_mcnemar_p")
    def pairs_of(key: str) -> list[tuple] | None:
        """(baseline, other) of an outcome that only some runs.csv files have, or None where
        any paired run lacks it."""
        if shared and all(getattr(side[s], key) is not None for side in (baseline, other) for s in shared):
            return [(getattr(baseline[s], key), getattr(other[s], key)) for s in shared]
        return None

    escapes = {}
    if (escape_pairs := pairs_of("escaped")) is not None:
        escapes = _paired_counts("escape", escape_pairs)
    worst = {}
    if (worst_pairs := pairs_of("worst_scene_pct")) is not None:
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
            print(f"| {s} | {a.test1_agent} | {a.test1_success_pct:.1f} % | {'yes' if a.solves_all_scenes else 'no'} "
                  f"| {b.test1_agent} | {b.test1_success_pct:.1f} % | {'yes' if b.solves_all_scenes else 'no'} |")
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
