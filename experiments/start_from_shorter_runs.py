"""Start a campaign's runs from shorter runs of the same config (a screen's), where the records
prove that the campaign's run would have evolved them bit for bit.

A run is a pure function of its config, so a 2000-generation run of a screen's config repeats
the screen's 500 generations and goes on. This copies each shorter run's records and its last
checkpoint into the campaign's run directory, under the campaign's config; the campaign then
resumes it from there instead of evolving the first generations again. A shorter run is used
only when its config equals the campaign run's in everything but

- ``generations`` (it must be shorter), and
- ``optimizer.restart``, and then only when both restart settings restart the run after the
  same generations of its records (:func:`roadevo.optim.restarts.restart_generations`, a pure
  function of the records): a run that one of them would have restarted starts afresh, and
- ``fitness.worst_scene_weight`` and ``fitness.worst_scene_from_generation``, when both give
  every generation of the shorter run the same weight (a blend that starts after them).

Anything else is refused per run, with the reason, and that run is left for the campaign to
evolve from generation 0. The shorter runs' checkpoints may be kept elsewhere than their
records (``--checkpoints``; a finished screen run is committed without them)::

    python experiments/start_from_shorter_runs.py experiments/sharp-roads-2000.campaign.toml \\
        --out docs/results/sharp-roads-2000 --variant sharp-roads-restart \\
        --from docs/results/test-like-screen/sharp-roads \\
        --checkpoints /work/archive/docs/results/test-like-screen/sharp-roads
    roadevo campaign experiments/sharp-roads-2000.campaign.toml --out docs/results/sharp-roads-2000

A campaign started this way and one evolved from scratch hold the same runs (tested), apart
from the ``seconds`` column of the copied generations.
"""

from __future__ import annotations

import argparse
import dataclasses
import shutil
import sys
from pathlib import Path

from roadevo.campaigns.campaign import campaign_plan, claim_directory, load_spec
from roadevo.config import ExperimentConfig, config_from_dict, config_to_toml, load_config
from roadevo.errors import RoadevoError
from roadevo.evolution.rundir import (BEST_GENOMES_FILE, CHECKPOINT_FILE, CONFIG_FILE, GENERATIONS_FILE,
                                      atomic_write_bytes, load_checkpoint, read_generations, run_dir_name)
from roadevo.optim.restarts import restart_generations
from roadevo.trial.fitness import worst_scene_weight_at


def differences(planned: ExperimentConfig, shorter: ExperimentConfig, std_history: list[float],
                best_history: list[float] = ()) -> list[str]:
    """Why the shorter run is not the start of the planned one ([] when it is), from its records'
    spread and best fitness per generation (the best only for a blend started by the escape)."""
    reasons = []
    if shorter.generations >= planned.generations:
        reasons.append(f"it has {shorter.generations} generations, not fewer than the campaign's {planned.generations}")
    planned_restarts = restart_generations(std_history, planned.optimizer.restart)
    shorter_restarts = restart_generations(std_history, shorter.optimizer.restart)
    if planned_restarts != shorter_restarts:
        reasons.append(f"the campaign's optimizer.restart restarts it after generations {planned_restarts}, "
                       f"its own after {shorter_restarts}")
    weights = lambda cfg: [worst_scene_weight_at(cfg.fitness, g, best_history) for g in range(shorter.generations)]  # noqa: E731
    if weights(planned) != weights(shorter):
        reasons.append("the campaign's fitness.worst_scene_weight ranks some of its generations otherwise than it was ranked")
    same_otherwise = dataclasses.replace(
        planned, generations=shorter.generations,
        optimizer=dataclasses.replace(planned.optimizer, restart=shorter.optimizer.restart),
        fitness=dataclasses.replace(planned.fitness, worst_scene_weight=shorter.fitness.worst_scene_weight,
                                    worst_scene_from_generation=shorter.fitness.worst_scene_from_generation,
                                    worst_scene_after_escape=shorter.fitness.worst_scene_after_escape))
    if same_otherwise != shorter:
        fields = [f"{section.name}" for section in dataclasses.fields(shorter)
                  if getattr(same_otherwise, section.name) != getattr(shorter, section.name)]
        reasons.append(f"its config differs in {', '.join(fields)}")
    return reasons


def start_run(planned_cfg: ExperimentConfig, target: Path, shorter: Path, checkpoints: Path) -> str | None:
    """Copy the shorter run into ``target`` if it is the start of the planned run; returns why
    not (None when copied)."""
    if target.exists() and any(target.iterdir()):
        return f"{target} holds files already"
    shorter_cfg = load_config(shorter / CONFIG_FILE)
    records = read_generations(shorter)
    if len(records) != shorter_cfg.generations:
        return f"{shorter / GENERATIONS_FILE}: {len(records)} of its {shorter_cfg.generations} generations recorded"
    reasons = differences(planned_cfg, shorter_cfg, [float(r["std_fitness"]) for r in records],
                          [float(r["best_fitness"]) for r in records])
    if reasons:
        return "; ".join(reasons)
    if not (checkpoints / CHECKPOINT_FILE).exists():
        return f"{checkpoints / CHECKPOINT_FILE}: missing"
    target.mkdir(parents=True, exist_ok=True)
    for name, source in ((GENERATIONS_FILE, shorter), (BEST_GENOMES_FILE, shorter), (CHECKPOINT_FILE, checkpoints)):
        shutil.copy2(source / name, target / name)
    atomic_write_bytes(target / CONFIG_FILE, config_to_toml(planned_cfg).encode())  # as evolve() writes it
    try:
        state = load_checkpoint(target, planned_cfg)  # the checkpoint matches the records it came with
    except RoadevoError:
        shutil.rmtree(target)
        raise
    if state.next_generation != len(records):
        shutil.rmtree(target)
        return f"{checkpoints / CHECKPOINT_FILE}: at generation {state.next_generation}, not the run's end {len(records)}"
    return None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("spec", type=Path, help="the campaign spec (.campaign.toml)")
    parser.add_argument("--out", type=Path, required=True, help="the campaign's directory (created if new)")
    parser.add_argument("--variant", required=True, help="the campaign variant whose runs to start")
    parser.add_argument("--from", dest="shorter", type=Path, required=True,
                        help="the folder of the shorter runs (seed-N/ with config.toml and generations.csv)")
    parser.add_argument("--checkpoints", type=Path, default=None,
                        help="the folder of the shorter runs' checkpoints (seed-N/checkpoint.npz); default: --from")
    args = parser.parse_args(argv)
    checkpoints = args.checkpoints or args.shorter
    try:
        spec = load_spec(args.spec)
        if args.variant not in spec.variants:
            raise SystemExit(f"{args.spec}: no variant {args.variant!r} (it has {', '.join(spec.variants)})")
        claim_directory(spec, args.out)
        plan, _, _ = campaign_plan(spec, args.out)
        started = 0
        for run in plan:
            if run.label.split("/")[0] != args.variant:
                continue
            name = run_dir_name(run.seed)
            if not (args.shorter / name / CONFIG_FILE).exists():
                print(f"{run.label}: no shorter run in {args.shorter / name}; left to evolve from generation 0")
                continue
            why_not = start_run(config_from_dict(run.config, str(run.out)), run.out, args.shorter / name, checkpoints / name)
            if why_not:
                print(f"{run.label}: not started from {args.shorter / name}: {why_not}")
            else:
                started += 1
                print(f"{run.label}: starts at generation {len(read_generations(run.out))} (from {args.shorter / name})")
    except RoadevoError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"{started} run(s) started from shorter runs; run the campaign to continue them")
    return 0


if __name__ == "__main__":
    sys.exit(main())
