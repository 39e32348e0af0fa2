"""The `rosco` command: one entry point; each part of the system registers its own sub-commands.

The backbone knows nothing above it, so it does not list them: every package that has
commands declares a `register(subparsers)` function in the `rosco.commands` entry-point group
of pyproject.toml, and this module loads what is installed.
"""
from __future__ import annotations

import argparse
import sys
from importlib.metadata import entry_points

from rosco.errors import UserError

COMMAND_GROUP = "rosco.commands"


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="rosco", description="ROSCo on LCM: behaviors for a simulated PR2")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    registered = entry_points(group=COMMAND_GROUP)
    if not registered:
        raise UserError(f"no sub-commands are installed (entry-point group '{COMMAND_GROUP}'): "
                        f"install the project first, e.g. `make venv`")
    for entry in registered:
        entry.load()(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    try:
        parser = build_parser()
    except UserError as err:
        print(f"rosco: error: {err}", file=sys.stderr)
        return err.exit_code
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except UserError as err:
        print(f"rosco {args.command}: error: {err}", file=sys.stderr)
        return err.exit_code
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # e.g. `rosco blocks | head`: the reader has what it wanted
        sys.stderr.close()
        return 0


if __name__ == "__main__":
    sys.exit(main())
