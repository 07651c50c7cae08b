"""``roadevo report``: one Markdown report over runs (fitness curves, table of runs, test figures)."""

from __future__ import annotations

import argparse
from pathlib import Path

EPILOG = """\
The report holds:
  - the best and mean fitness per generation of every run (a PNG beside the report);
  - a table of runs: perception, generations, final and best-ever best fitness, and the
    success of the run's best agent (fittest individual of its fittest generation) on the
    75 Test I trials of each colour scene. A run "solves all three scenes" when that
    success is at least 50 % in every scene; this evaluation runs when the report is made;
  - Table 2 and links to Figures 4 and 6 and their CSVs, when --test1 / --test2 hold them
    (made by `roadevo test1` and `roadevo test2`).

examples:
  roadevo report runs/seed-* --out report.md
  roadevo report runs/seed-2 runs/grey-1 --test1 results/test1 --test2 results/test2 --out results/report.md
"""


def register(sub) -> None:
    p = sub.add_parser(
        "report",
        help="write a Markdown report over runs: fitness curves, which runs solve all scenes, test figures",
        description="Write one Markdown report over one or more run directories.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("run_dirs", nargs="+", type=Path, metavar="RUN_DIR", help="run directory made by `roadevo evolve`")
    p.add_argument("--out", type=Path, default=Path("report.md"), help="report file (default: ./report.md)")
    p.add_argument("--test1", type=Path, default=Path("test1"), help="output directory of `roadevo test1` (default: ./test1)")
    p.add_argument("--test2", type=Path, default=Path("test2"), help="output directory of `roadevo test2` (default: ./test2)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args) -> int:
    from roadevo.analysis.report import build_report

    out = build_report(args.run_dirs, args.out, args.test1, args.test2, args.quiet)
    if not args.quiet:
        print(f"wrote {out}")
    return 0
