"""The `rosco` command: one entry point, one sub-command per module that owns it."""
from __future__ import annotations

import argparse
import importlib
import sys

from rosco.errors import UserError

# Each module defines register(subparsers), adding its sub-commands with a `func`.
COMMAND_MODULES = (
    "rosco.launch.cli",
    "rosco.channels_cli",
    "rosco.frames_cli",
    "rosco.ping",
    "rosco.spy",
    "rosco.logs",
    "executive.cli",
    "executive.library",
    "executive.graph",
    "services.perception.cli",
    "benchmarks.cli",
    "rosco.demo",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="rosco", description="ROSCo on LCM: behaviors for a simulated PR2")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in COMMAND_MODULES:
        importlib.import_module(module).register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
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
