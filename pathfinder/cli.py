"""The ``pathfinder`` command line: one sub-command per module in ``pathfinder.commands``.

Bad input (a malformed maze file, an unknown option value) exits with status 2
and a one-line message, never a traceback: users run this beside an arena.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from pydantic import ValidationError

from pathfinder.commands import COMMANDS
from pathfinder.errors import UsageError
from pathfinder.maze.model import MazeError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pathfinder",
        description="Explore a labyrinth, find the target, come home by the shortest path.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in COMMANDS:
        module.register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "handler", None):
        parser.print_help()
        return 2
    try:
        return int(args.handler(args) or 0)
    except (MazeError, UsageError, ValidationError) as exc:
        print(f"pathfinder: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
