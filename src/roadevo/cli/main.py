"""Entry point of the ``roadevo`` command.

Each subcommand lives in its own module of this package and exposes
``register(subparsers)``, which adds its parser and sets ``func`` to a callable
taking the parsed arguments and returning an exit code.
"""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
import threading

from roadevo import __version__
from roadevo.errors import RoadevoError

SUBCOMMAND_MODULES = [
    "roadevo.cli.road_cmd",
    "roadevo.cli.render_cmd",
    "roadevo.cli.evolve_cmd",
    "roadevo.cli.campaign_cmd",
    "roadevo.cli.replay_cmd",
    "roadevo.cli.video_cmd",
    "roadevo.cli.plot_cmd",
    "roadevo.cli.test1_cmd",
    "roadevo.cli.test2_cmd",
    "roadevo.cli.report_cmd",
]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="roadevo",
        description="Evolve CTRNN road followers that choose how they see colour (ECAL 2013 replication).",
    )
    parser.add_argument("--version", action="version", version=f"roadevo {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in SUBCOMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


class Terminated(BaseException):
    """SIGTERM, raised wherever the command is, so that its ``with`` blocks close: a campaign's
    worker pool terminates its workers (without this they outlive a killed driver and go on
    writing their runs) and a run's lock is let go."""


def _terminate(signum, frame):
    raise Terminated


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    in_main_thread = threading.current_thread() is threading.main_thread()  # the only one that may set handlers
    previous = signal.signal(signal.SIGTERM, _terminate) if in_main_thread else None
    try:
        return int(args.func(args) or 0)
    except RoadevoError as e:
        print(f"roadevo {args.command}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"roadevo {args.command}: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print(f"roadevo {args.command}: terminated (SIGTERM); the files already written are kept", file=sys.stderr)
        return 128 + signal.SIGTERM
    finally:
        if in_main_thread:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
