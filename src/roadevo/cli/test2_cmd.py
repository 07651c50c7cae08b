"""``roadevo test2``: the paper's post-evaluation Test II on one or more agents."""

from __future__ import annotations

import argparse
from pathlib import Path

from roadevo.camera.sensor import PRESETS
from roadevo.cli.test1_cmd import add_suite_seed_argument

EPILOG = """\
AGENT is a run directory (its fittest generation's best individual), RUN_DIR:GEN (the best
individual of generation GEN) or a genome file (.npy, or .json list of 243 numbers).

Trials: each of the 30 ordered (road, ground) pairs of the six textures G (grass), S (sand),
B (blue asphalt), T1, T2, T3 (asphalt 1-3) on ROADS evolution-style roads (20 tiles, turns
within ±20 degrees, first bend alternating left and right; fixed by --suite-seed), start heading 0:
30 x 75 = 2250 trials per agent by default. No channel is replaced by noise. A trial lasts
up to 200 s (1000 steps of 0.2 s) and succeeds when the robot reaches the penultimate tile. Run agents use
their run's settings from config.toml; genome files the default settings. The fast sensor
is the 'precise' preset unless --sensor-preset says otherwise (evolution's 'standard'
preset misses the fidelity contract with these textures).

Outputs in --out:
  test2.csv         one row per agent and trial
  figure6.png/.csv  per texture pair and agent a bar labelled AGENT/A/B: its dark part is the
                    success with A as road on B as ground, its light part the reverse, each
                    as a share of the pair's 2 x ROADS trials
  postevaluation.json  what made them: version, agents, trials, sensor preset, suite seed; its seconds

examples:
  roadevo test2 runs/seed-2:1834 runs/seed-6:1802 --out results/test2
  roadevo test2 best.npy --roads 10
"""


def register(sub) -> None:
    p = sub.add_parser(
        "test2",
        help="post-evaluation Test II: all 30 road/ground texture pairs (Fig. 6)",
        description="Evaluate agents on every ordered pair of the six Test II textures on evolution-style roads.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("agents", nargs="+", metavar="AGENT", help="RUN_DIR, RUN_DIR:GEN or genome file")
    p.add_argument("--roads", type=int, default=75, help="roads per texture pair (default: 75, the paper's)")
    p.add_argument("--out", type=Path, default=Path("test2"), help="output directory (default: ./test2)")
    p.add_argument("--sensor-preset", choices=tuple(PRESETS) + ("run",), default="precise",
                   help="fast-sensor preset (default: precise, the one that meets the fidelity contract with the "
                        "Test II textures; 'run': each run's own)")
    add_suite_seed_argument(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args) -> int:
    from roadevo.analysis.postevaluation_files import run_test2

    preset = None if args.sensor_preset == "run" else args.sensor_preset
    files = run_test2(args.agents, args.roads, args.out, preset, args.quiet, suite_seed=args.suite_seed)
    if not args.quiet:
        print(f"wrote {files.trials_csv}, {files.figure6_png}, {files.figure6_csv}")
    return 0
