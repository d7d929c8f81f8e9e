"""The ``tweenlab`` command: subcommands, and one policy for errors.

Every error the project raises for bad input is a ``ValueError`` subclass whose
message names the file, field, index or value; here it becomes one line on
stderr and exit status 2, never a traceback.  Unreadable or missing files
(``OSError``) are treated the same way.
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys
import warnings

from . import __version__

#: Subcommand modules under tweenlab.commands, in the order ``--help`` lists them.
COMMANDS = ("experiment", "render", "render_model", "resize", "compare_upscale", "plot", "info", "sweep")

EXIT_BAD_INPUT = 2

# numba's OpenMP workers spin while idle by default; on a 2-core laptop a spinning worker takes the core
# its own master needs, and every parallel region then waits for a scheduler tick. The command line owns
# its process, so it asks for sleeping workers before numba starts them (a user's setting wins).
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="tweenlab",
        description="Keyframe interpolation you can see, read and measure: in-betweening, rendering, resampling.",
    )
    parser.add_argument("--version", action="version", version=f"tweenlab {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"tweenlab.commands.{name}").register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "run", None):
        parser.print_help()
        return 0
    try:
        with warnings.catch_warnings():
            # A warning is for the user: one plain line naming the command, not our source line.
            warnings.showwarning = lambda message, category, *_, **__: print(
                f"tweenlab {args.command}: warning: {message}", file=sys.stderr)
            return int(args.run(args) or 0)
    except (ValueError, OSError) as error:
        print(f"tweenlab {args.command}: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"tweenlab {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
