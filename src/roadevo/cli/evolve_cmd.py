"""``roadevo evolve``: run the paper's experiment (or a config file's) with progress and checkpoints."""

from __future__ import annotations

import sys
from pathlib import Path

from roadevo.cli.campaign_cmd import add_backend_arguments, backend_from_args
from roadevo.config import ExperimentConfig, config_from_dict, config_to_dict, load_configs
from roadevo.errors import ConfigError
from roadevo.evolution.rundir import run_dir_name


def register(sub) -> None:
    p = sub.add_parser(
        "evolve",
        help="evolve road-following controllers (default: the paper's experiment)",
        description=(
            "Evolve CTRNN controllers. Without --config this is the paper's experiment: population 60, "
            "2000 generations, 6 new environments per generation (2 roads x 3 colour scenes), with the gene ranges and "
            "roulette selection of the research group's own simulator and colour scenes whose informative channels "
            "differ by H - L = 0.6 between road and ground (the 'lab' reading at high contrast; the lab reading at "
            "the 0.2 of roadevo 0.1.0 is --config experiments/readings/lab.toml, roadevo's first reading "
            "--config experiments/readings/first.toml, docs/readings.md). Beyond the paper, "
            "--config experiments/reliable-0.6.toml is roadevo's most reliable configuration so far (four roads per "
            "scene and generation, bends within +-40 degrees, restarts, the worst scene blended into fitness, 4000 "
            "generations, at the default's contrast; experiments/reliable.toml is the same at the lab reading's 0.2, "
            "experiments/reliable-escape-blend.toml the same with the blend started by each run's escape, as reliable "
            "on its ten seeds and with roadevo's best agent; docs/results.md). "
            "The run directory receives config.toml, generations.csv, best_genomes.npy and a checkpoint "
            "written atomically every run.checkpoint_seconds (the one before kept as checkpoint.prev.npz, to fall back to "
            "if the latest is damaged); --resume validates it and continues a killed run exactly. "
            "--optimizer cma-es or snes evolves with another optimiser instead of the paper's GA."
        ),
    )
    p.add_argument("--config", type=Path, action="append",
                   help="TOML file overriding any part of the default config (see docs/configuration.md); "
                   "repeat it to lay several files over one another in order, e.g. a reading and then a control: "
                   "--config experiments/readings/first.toml --config experiments/fixed-colour.toml")
    p.add_argument("--generations", type=int, help="number of generations (overrides the config; default 2000)")
    p.add_argument("--seed", type=int, help="master seed (overrides the config; default 1)")
    p.add_argument("--optimizer", metavar="NAME", help="optimizer.name: ga (the paper's, default), cma-es or snes "
                   "(overrides the config; their settings: docs/configuration.md)")
    p.add_argument("--out", type=Path, help="run directory (default: runs/seed-SEED)")
    p.add_argument("--resume", action="store_true", help="continue the run in --out from its last checkpoint")
    p.add_argument("--runs", type=int, default=1, help="independent runs with seeds SEED, SEED+1, ..., each in OUT/seed-S (default 1), run side by side "
                   "(see --workers); with --resume, --seed names the set's first seed. For variants x seeds: roadevo campaign")
    add_backend_arguments(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--print-config", action="store_true", help="print the resolved config as TOML and exit")
    p.set_defaults(func=run)


def resolve_config(args) -> ExperimentConfig:
    cfg = load_configs(args.config) if args.config else ExperimentConfig()
    changes = {}
    if args.generations is not None:
        changes["generations"] = args.generations
    if args.seed is not None:
        changes["seed"] = args.seed
    if args.optimizer is not None:
        changes["optimizer"] = {**config_to_dict(cfg.optimizer), "name": args.optimizer}
    if changes:
        data = config_to_dict(cfg)
        data.update(changes)
        cfg = config_from_dict(data, "command line")
    return cfg


def run(args) -> int:
    from roadevo.config import config_to_toml

    if args.resume and args.config:
        raise ConfigError("--resume continues the run(s) in --out with their saved config.toml: drop --config")
    if args.resume and args.seed is not None and args.runs == 1:
        raise ConfigError("--resume continues the run in --out with its saved config.toml: drop --seed")
    if args.resume and args.optimizer is not None:
        raise ConfigError("--resume continues the run(s) in --out with their saved config.toml: drop --optimizer")
    if args.resume and not args.out:
        raise ConfigError("--resume needs --out RUN_DIR")
    cfg = resolve_config(args)
    if args.print_config:
        print(config_to_toml(cfg), end="")
        return 0
    if args.runs < 1:
        raise ConfigError(f"--runs must be >= 1, got {args.runs}")
    backend = backend_from_args(args)
    if args.runs == 1 and backend.ray_address is not None:
        raise ConfigError("--ray runs sets of runs: give --runs K (into OUT/seed-S) or use roadevo campaign")
    if args.runs == 1:
        if backend.threads:
            import numba

            numba.set_num_threads(min(backend.threads, numba.config.NUMBA_NUM_THREADS))
        out = args.out or Path("runs") / run_dir_name(cfg.seed)
        _evolve_one(None if args.resume else cfg, out, args.resume, args.quiet, generations=args.generations)
        return 0
    from roadevo.campaigns.multirun import evolve_many

    evolve_many(cfg, args.out or Path("runs"), args.runs, args.resume, args.quiet, backend, generations=args.generations)
    return 0


def _evolve_one(cfg: ExperimentConfig | None, out: Path, resume: bool, quiet: bool, position: int = 0, generations: int | None = None) -> None:
    from roadevo.evolution.run import evolve
    from tqdm import tqdm

    bar = None

    def progress(rec, total):
        nonlocal bar
        if quiet:
            return
        if bar is None:
            bar = tqdm(total=total, initial=rec["generation"], unit="gen", desc=f"{out.name}", position=position, dynamic_ncols=True)
        bar.set_postfix(best=f"{rec['best_fitness']:.1f}", mean=f"{rec['mean_fitness']:.1f}", refresh=False)
        bar.update(1)

    def re_evolving(recorded: int) -> None:
        if not quiet:
            print(f"{out}: no checkpoint: evolving the run again from generation 0, each of its {recorded} recorded "
                  f"generations checked against its record, then on to {generations}", file=sys.stderr)

    state = evolve(cfg, out, resume=resume, generations=generations, on_generation=progress, on_re_evolve=re_evolving)
    if bar is not None:
        bar.close()
    if not quiet:
        last = state.records[-1] if state.records else None
        if last:
            print(f"{out}: {len(state.records)} generations; last best {last['best_fitness']:.2f}, mean {last['mean_fitness']:.2f}")
