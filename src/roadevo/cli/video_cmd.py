"""``roadevo video``: one trial of one agent as a video (.mp4 or .gif), frame by frame as the robot saw it."""

from __future__ import annotations

import argparse

from roadevo.cli.replay_cmd import add_agent_args, add_environment_args
from roadevo.errors import OutputError, UsageError

EPILOG = """\
Each frame shows one step: the camera image at the pose the robot sensed from, the 5x5 grid
the controller saw (alpha R + beta G + gamma B), the raw R, G, B grids (fast sensor, before
the scene's noise channel is replaced by noise), alpha/beta/gamma and the wheel speeds
(now and over the trial), a robot-centred close-up and a map of the whole road, and step,
distance, tiles reached and fitness so far. The step that leaves the road is marked.
The trial is exactly `roadevo replay`'s with the same flags (same engine and seeds);
--trace writes the same CSV as `roadevo replay --trace`.

examples:
  roadevo video runs/seed-1 --scene 2 --road-seed 3 --heading 20 --out trial.mp4
  roadevo video runs/seed-1 --generation 1800 --scene 3 --out trial.gif --every 2
  roadevo video genome.npy --road bend30.json --steps 400 --out bend.mp4 --trace bend.csv
  roadevo video runs/seed-1 --scene 1 --out trial.mp4 --still frame.png --still-step 60
"""


def register(sub) -> None:
    p = sub.add_parser(
        "video",
        help="write a video of one trial (camera, grids, colour weights, map)",
        description="Run one agent on one environment (exactly as `roadevo replay`) and write the trial as a video.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_agent_args(p)
    add_environment_args(p)
    p.add_argument("--out", required=True, help="video file: .mp4 (H.264, imageio-ffmpeg) or .gif (Pillow)")
    p.add_argument("--every", type=int, default=1, metavar="K", help="one frame every K steps (the last step always gets one); default 1")
    p.add_argument("--fps", type=float, default=10.0, help="frames per second (a step is 0.2 s: 5 is real time with --every 1); default 10")
    p.add_argument("--dpi", type=int, help="frame resolution: 16x9 inches at this dpi (default 80 = 1280x720 for .mp4, 50 = 800x450 for .gif)")
    p.add_argument("--trace", help="also write the trial's per-step CSV trace here (the columns of `roadevo replay --trace`)")
    p.add_argument("--still", help="also write one frame as PNG here")
    p.add_argument("--still-step", type=int, help="step of the --still frame (default: the middle of the trial)")
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    p.set_defaults(func=run)


def run(args) -> int:
    from pathlib import Path

    from roadevo.analysis.video import write_video
    from roadevo.evaluation.agents import load_agent, run_config
    from roadevo.evaluation.replay import write_trace
    from roadevo.evaluation.trial_record import record_trial
    from roadevo.evolution.run import trial_settings

    out = Path(args.out)
    if out.suffix.lower() not in (".mp4", ".gif"):
        raise UsageError(f"--out {out}: expected a .mp4 or .gif file")
    if args.every < 1 or not args.fps > 0:
        raise UsageError(f"--every must be >= 1 and --fps > 0, got {args.every} and {args.fps}")
    if args.dpi is not None and not 10 <= args.dpi <= 400:
        raise UsageError(f"--dpi must be in 10..400, got {args.dpi}")
    for p in (out, args.trace, args.still):
        if p and not Path(p).resolve().parent.is_dir():
            raise OutputError(f"{p}: directory {Path(p).resolve().parent} does not exist")
    agent = load_agent(args.agent, args.generation)
    cfg = run_config(agent)
    from roadevo.cli.replay_cmd import environment_from_args

    scene, road = environment_from_args(args, cfg)
    road_name = Path(args.road).name if args.road else f"seed {0 if args.road_seed is None else args.road_seed}"
    record = record_trial(agent.genome, scene, road, args.heading, args.steps, args.noise_seed, trial_settings(cfg),
                          agent.label, road_name, cfg.camera)
    if args.trace:
        write_trace(args.trace, record.trace)
    info = write_video(record, out, args.every, args.fps, args.dpi, progress=not args.quiet,
                       still=args.still, still_step=args.still_step)
    if not args.quiet:
        s = record.summary
        outcome = "left the road" if s["left_road"] else ("reached the penultimate tile" if s["reached_penultimate"] else "stayed on the road")
        print(f"{out}: {info['frames']} frames {info['width']}x{info['height']} in {info['seconds']:.1f} s; "
              f"agent {agent.label} in {scene.name} {outcome} after {s['steps']} steps, fitness {s['fitness']:.3f}")
    return 0
