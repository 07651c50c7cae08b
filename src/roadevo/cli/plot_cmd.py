"""``roadevo plot``: figures of evolutionary runs (fitness curves, colour strategy, Test I trajectories)."""

from __future__ import annotations

import argparse
from pathlib import Path

from roadevo.errors import UsageError

EPILOG = """\
files written into --out:
  fitness-curves.png       best and mean +- std fitness per generation, the runs overlaid
  colour-weights.png       alpha, beta, gamma over one trial in each colour scene (the trial of
                           `roadevo replay AGENT --scene S --road-seed R --heading H`), for the best agent
  test1-trajectories.png   the best agent's paths over the 15 Test I road shapes (3 scenes x 5 headings each)
The best agent is the fittest generation's best individual of the run with the highest best
fitness; with --each-run the agent figures are drawn for every run (colour-weights-LABEL.png, ...).

examples:
  roadevo plot runs/seed-1 runs/seed-2 runs/seed-3 --out plots
  roadevo plot runs/seed-* --what fitness --out docs/img
  roadevo plot runs/seed-6 --what colour,trajectories --road-seed 4 --heading 22.5
"""


def register(sub) -> None:
    p = sub.add_parser(
        "plot",
        help="plot runs: fitness curves, colour weights per scene, Test I trajectories",
        description="Draw PNG figures of evolutionary runs and of their best agent.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("runs", nargs="+", type=Path, metavar="RUN_DIR", help="run directory made by `roadevo evolve`")
    p.add_argument("--out", type=Path, default=Path("plots"), help="output directory (default: ./plots)")
    p.add_argument("--what", default="fitness,colour,trajectories",
                   help="comma-separated figures to draw: fitness, colour, trajectories (default: all)")
    p.add_argument("--each-run", action="store_true", help="agent figures for each run's best agent, not only the overall best")
    p.add_argument("--road-seed", type=int, default=0, help="colour-weights trial: road seed, as `roadevo replay` (default 0)")
    p.add_argument("--heading", type=float, default=0.0, help="colour-weights trial: start heading in degrees (default 0)")
    p.add_argument("--steps", type=int, default=180, help="colour-weights trial: maximum steps (default 180)")
    p.add_argument("--noise-seed", type=int, default=0, help="colour-weights trial: noise seed (default 0)")
    p.add_argument("--quiet", action="store_true", help="no progress bar or list of files")
    p.set_defaults(func=run)


def run(args) -> int:
    from roadevo.analysis.plots import PLOT_KINDS, make_plots
    from roadevo.evolution.rundir import require_run_dir

    kinds = tuple(k.strip() for k in args.what.split(",") if k.strip())
    bad = [k for k in kinds if k not in PLOT_KINDS]
    if bad or not kinds:
        raise UsageError(f"--what: unknown figure {', '.join(bad) or '(none given)'}: expected some of {', '.join(PLOT_KINDS)}")
    if args.steps < 1:
        raise UsageError(f"--steps must be >= 1, got {args.steps}")
    for d in args.runs:
        require_run_dir(d)
    paths = make_plots(args.runs, args.out, kinds, args.each_run, args.road_seed, args.heading, args.steps,
                       args.noise_seed, progress=not args.quiet)
    if not args.quiet:
        for p in paths:
            print(f"wrote {p}")
    return 0
