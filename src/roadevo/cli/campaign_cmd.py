"""``roadevo campaign``: config variants × seeds from one spec, post-evaluated and aggregated."""

from __future__ import annotations

import argparse
from pathlib import Path

from roadevo.errors import UsageError

EPILOG = """\
SPEC.toml (docs/campaigns.md has every key):
  [campaign]
  base = "base.toml"          # optional, relative to the spec; default: the paper's config
  seeds = [1, 2, 3, 4, 5]
  [base]                      # optional inline overrides of the base config
  generations = 500
  [variants.dynamic]          # one table per variant: any config overrides (may be empty)
  [variants.grey.trial]
  perception = "grey"
  [post]                      # optional post-steps, in each run directory
  test1_top = 100             # Test I of the top 100 generations -> RUN/test1/
  test2_roads = 75            # Test II of the best Test I agent  -> RUN/test2/

Outputs in --out: campaign.toml (the resolved spec), VARIANT/seed-S/ (ordinary run
directories), runs.csv, aggregate.csv, aggregate.md, aggregate.png (per variant: runs that
escaped the blind driver, road followers, runs that solve all three scenes, best
Test I, with 95 % intervals).

Rerunning the same command skips finished runs and resumes interrupted ones exactly; a spec
that changed under an existing campaign is refused, naming what changed, unless it only extends
the campaign (generations raised, seeds added, post-steps changed: docs/campaigns.md).

examples:
  roadevo campaign experiments/paper.campaign.toml --out runs/paper
  roadevo campaign spec.toml --out runs/c --workers 4 --threads 2
  roadevo campaign spec.toml --out /shared/c --ray auto     # on a Ray cluster (ray start --head)
"""


def add_backend_arguments(p) -> None:
    """--workers, --threads and --ray: shared by ``campaign`` and ``evolve --runs``."""
    p.add_argument("--workers", type=int, default=0,
                   help="local worker processes, one run each at a time (default: one per run, up to one per core)")
    p.add_argument("--threads", type=int, default=0,
                   help="Numba threads per run (default: the cores shared among the workers; on Ray the cluster's CPUs "
                        "shared among the runs)")
    p.add_argument("--ray", nargs="?", const="", default=None, metavar="ADDRESS",
                   help="run on Ray instead of local workers: no ADDRESS for ray.init() (a local Ray, or RAY_ADDRESS), "
                        "'auto' for the cluster of `ray start --head`, or HOST:PORT. The run directories must be on "
                        "storage every node mounts at the same path")
    p.add_argument("--ray-retries", type=int, default=3, metavar="N",
                   help="reruns of a run whose Ray worker or node died; each resumes from the run's checkpoint (default 3)")


def backend_from_args(args):
    from roadevo.campaigns.multirun import Backend

    for name in ("workers", "threads", "ray_retries"):
        if getattr(args, name) < 0:
            raise UsageError(f"--{name.replace('_', '-')} must be >= 0, got {getattr(args, name)}")
    if args.ray is not None and args.workers:
        raise UsageError("--workers is for local runs; on Ray, --threads sets the CPUs of each run")
    return Backend(args.workers, args.threads, args.ray, args.ray_retries)


def register(sub) -> None:
    p = sub.add_parser(
        "campaign",
        help="evolve config variants x seeds from one spec file, post-evaluate and aggregate them",
        description="Run a campaign: every variant of SPEC.toml with every seed, each an ordinary run directory "
        "OUT/VARIANT/seed-S; then the spec's post-steps and an aggregate per variant.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("spec", type=Path, metavar="SPEC.toml", help="campaign spec (docs/campaigns.md)")
    p.add_argument("--out", type=Path, required=True, help="campaign directory (rerun with the same one to continue)")
    add_backend_arguments(p)
    p.add_argument("--print-spec", action="store_true", help="print the resolved spec as TOML and exit")
    p.add_argument("--so-far", action="store_true",
                   help="write the aggregate of the runs finished so far to OUT/so-far/ and exit (starts nothing; "
                        "safe while the campaign runs)")
    p.add_argument("--seeds", type=_seed_list, metavar="SEEDS",
                   help="only the runs of these of the spec's seeds this time, e.g. 201-205,207 (a campaign shared out "
                        "between machines or sessions into the same OUT); until every run is finished, the aggregate "
                        "goes to OUT/so-far/")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def _seed_list(text: str) -> list[int]:
    from roadevo.campaigns.campaign import parse_seed_list

    try:
        return parse_seed_list(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def run(args) -> int:
    from roadevo.campaigns.campaign import _resolved_toml, aggregate_so_far, load_spec, run_campaign

    spec = load_spec(args.spec)
    if args.print_spec:
        print(_resolved_toml(spec), end="")
        return 0
    if args.so_far and args.seeds is not None:
        raise UsageError("--so-far starts nothing: it takes no --seeds")
    if args.so_far:
        files = aggregate_so_far(spec, args.out)
        if not args.quiet:
            print(files[2].read_text(), end="")
            print(f"wrote {', '.join(str(f) for f in files)}")
        return 0
    run_campaign(spec, args.out, backend_from_args(args), args.quiet, seeds=args.seeds)
    return 0
