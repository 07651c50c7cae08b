"""``roadevo replay``: one agent on one environment, with the fitness terms and an optional trace."""

from __future__ import annotations

import argparse
import json

from roadevo.errors import ConfigError


def add_environment_args(p: argparse.ArgumentParser) -> None:
    """Flags choosing one environment (shared by replay and video)."""
    p.add_argument("--scene", type=int, choices=(1, 2, 3), help="colour scene of Table 1 (default 1)")
    p.add_argument("--road-texture", help="road texture: grass, sand, blue-asphalt, asphalt1..3 or an image file")
    p.add_argument("--ground-texture", help="ground texture (as --road-texture)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--road-seed", type=int, help="seed of an evolution-style random road (20 tiles, ±20°, first bend left); default 0")
    g.add_argument("--road", help="road JSON file (see `roadevo road`)")
    p.add_argument("--heading", type=float, default=0.0, help="start heading in degrees relative to the first tile (default 0)")
    p.add_argument("--steps", type=int, default=180, help="maximum number of 0.2 s steps (default 180, the paper's trial)")
    p.add_argument("--noise-seed", type=int, default=0, help="seed of the noise channel's draws (default 0)")


def add_agent_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("agent", help="run directory or genome file (.npy, or .json list of 243 numbers)")
    p.add_argument("--generation", type=int, help="with a run directory: best of this generation (default: the fittest generation)")


def register(sub) -> None:
    p = sub.add_parser(
        "replay",
        help="run one agent on one environment and print the outcome",
        description="Run one agent on one environment with the evolution engine and print the fitness terms and outcome.",
    )
    add_agent_args(p)
    add_environment_args(p)
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.add_argument("--trace", help="write a per-step CSV trace here")
    p.set_defaults(func=run)


def environment_from_args(args, cfg):
    from roadevo.evaluation.replay import make_road, make_scene

    if args.steps < 1:
        raise ConfigError(f"--steps must be >= 1, got {args.steps}")
    scene = make_scene(args.scene, args.road_texture, args.ground_texture, cfg.environments.texture_seed,
                       cfg.environments.scene_contrast)
    road = make_road(args.road, args.road_seed, cfg.environments.tiles, cfg.environments.bound_deg,
                     tile_angles=cfg.environments.tile_angles)
    return scene, road


def run(args) -> int:
    from roadevo.evaluation.agents import load_agent, run_config
    from roadevo.evaluation.replay import replay, write_trace
    from roadevo.evolution.run import trial_settings

    agent = load_agent(args.agent, args.generation)
    cfg = run_config(agent)
    scene, road = environment_from_args(args, cfg)
    summary, trace = replay(agent.genome, scene, road, args.heading, args.steps, args.noise_seed, trial_settings(cfg), cfg.camera)
    summary = {"agent": agent.label, "scene": scene.name, **summary}
    if args.trace:
        write_trace(args.trace, trace)
    if args.json:
        print(json.dumps(summary))
    else:
        outcome = "left the road" if summary["left_road"] else ("reached the penultimate tile" if summary["reached_penultimate"] else "stayed on the road")
        print(f"agent {summary['agent']} in {summary['scene']}: {outcome} after {summary['steps']} steps, "
              f"tile {summary['tiles_reached']} of {summary['n_tiles']}")
        print(f"fitness {summary['fitness']:.3f} = eta {summary['eta']} x lambda {summary['lambda']} x "
              f"(wheel term {summary['wheel_term_mean']:.3f} + distance term {summary['distance_term']:.3f}; D_a/D_r = {summary['distance_ratio']:.4f})")
    return 0
