"""``roadevo test1``: the paper's post-evaluation Test I on the best agents of one or more runs."""

from __future__ import annotations

import argparse
from pathlib import Path

from roadevo.camera.sensor import PRESETS
from roadevo.evaluation.postevaluation import DEFAULT_SUITE_SEED
from roadevo.scene.road import TILE_ANGLE_READINGS

EPILOG = """\
Trials: 15 road shapes of 28 tiles (27 spacings x 1.05 m = 28.35 m, the paper's 28 m):
2 random roads for each bound ±20, ±30, ±40, ±50 degrees (one starting left, one right;
their angles read as the runs' environments.tile_angles, or as --tile-angles says),
constant bends of 20, 30, 40 degrees per tile (one starting left, one right; the direction
reverses once the turn since the last reversal reaches 110 degrees) and one straight road;
each in the 3 colour scenes (at the run's environments.scene_contrast, or at --scene-contrast),
from 5 start headings (-45, -22.5, 0, 22.5, 45 degrees from the first tile) = 225 trials, the
same for every agent (fixed by --suite-seed, disjoint from evolution's). A trial lasts up to 200 s (1000 steps of
the paper's 0.2 s; a run with another control step keeps the 200 s) and
succeeds when the robot reaches the penultimate tile. Each agent is run with its run's
settings from config.toml (perception included: a 'grey' or 'fixed' run is tested as such).

Outputs in --out:
  test1.csv     one row per agent and trial (success, tiles reached, % of the way to the
                penultimate tile, steps)
  table2.md/.csv  the top ten agents: Run-Gen., Success %, Mean distance, Std. dev.
                (mean and population std of the % of tiles traversed over FAILED trials)
  figure4.png/.csv  success of the best agent of each run by scene, road shape, heading
  postevaluation.json  what made them: version, agents, trials, sensor preset, tile angles,
                scene contrast (null: each run's own), suite seed; its seconds

examples:
  roadevo test1 runs/seed-2 runs/seed-6 --out results/test1
  roadevo test1 runs/seed-* --top 20
  roadevo test1 runs/seed-6:1802 --sensor-preset precise --out results/test1-6-1802
  roadevo test1 runs/absolute-seed-1 --tile-angles cumulative --out results/test1-cumulative
  roadevo test1 runs/high-contrast-seed-1 --scene-contrast 0.2 --out results/test1-at-0.2
  roadevo test1 runs/seed-6:1802 --suite-seed 2014 --out results/test1-6-1802-fresh
"""


def register(sub) -> None:
    p = sub.add_parser(
        "test1",
        help="post-evaluation Test I: unseen road shapes and start headings (Table 2, Fig. 4)",
        description="Evaluate the fittest individual of each of the TOP generations with the highest best "
        "fitness of every run (or single agents: RUN_DIR:GEN, genome files) on the paper's 225 Test I trials.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("run_dirs", nargs="+", metavar="RUN_DIR",
                   help="run directory made by `roadevo evolve` (its TOP agents), RUN_DIR:GEN (the best individual of "
                   "generation GEN alone) or a genome file (.npy, or .json list of 243 numbers; the default settings)")
    p.add_argument("--top", type=int, default=100, help="generations per run, by best fitness (default: 100, the paper's)")
    p.add_argument("--out", type=Path, default=Path("test1"), help="output directory (default: ./test1)")
    p.add_argument("--sensor-preset", choices=tuple(PRESETS), help="fast-sensor preset (default: each run's own)")
    p.add_argument("--tile-angles", choices=TILE_ANGLE_READINGS,
                   help="read the random roads' angles this way instead of as the runs did (default: the runs' "
                   "environments.tile_angles, which they must share): compares runs of two readings on one suite")
    p.add_argument("--scene-contrast", type=float, metavar="C",
                   help="H - L of Table 1's colour scenes, in [0, 1], for every agent instead of each run's own "
                   "environments.scene_contrast: tests agents in scenes harder or easier than those they evolved in")
    add_suite_seed_argument(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def add_suite_seed_argument(p: argparse.ArgumentParser) -> None:
    """``--suite-seed N`` of Tests I and II."""
    p.add_argument("--suite-seed", type=int, default=DEFAULT_SUITE_SEED, metavar="N",
                   help="seed of the suite's random roads and noise (default: %(default)s, the suite of every result in docs/): "
                   "another gives a fresh suite of the same design, to score agents on trials they were not chosen on")


def run(args) -> int:
    from roadevo.analysis.postevaluation_files import run_test1

    files = run_test1(args.run_dirs, args.top, args.out, args.sensor_preset, args.quiet, tile_angles=args.tile_angles,
                      scene_contrast=args.scene_contrast, suite_seed=args.suite_seed)
    if not args.quiet:
        print(f"wrote {files.trials_csv}, {files.table2_md}, {files.table2_csv}, {files.figure4_png}, {files.figure4_csv}")
    return 0
