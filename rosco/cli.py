"""The `rosco` command: one entry point; each part of the system registers its own sub-commands.

The backbone knows nothing above it, so it does not list them: every package that has
commands declares a `register(subparsers)` function in the `rosco.commands` entry-point group
of pyproject.toml, one entry per command it adds, and this module loads what is installed:
only the module of the command asked for (a command's start-up then costs that module's
imports, not every part's), or all of them for help and for a word no entry names.
"""
from __future__ import annotations

import argparse
import signal
import sys
from importlib.metadata import entry_points

from rosco.errors import UserError

COMMAND_GROUP = "rosco.commands"


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The parser with the sub-commands of the command `argv` names (all, if it names none)."""
    parser = argparse.ArgumentParser(prog="rosco", description="ROSCo on LCM: behaviors for a simulated PR2")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    registered = entry_points(group=COMMAND_GROUP)
    if not registered:
        raise UserError(f"no sub-commands are installed (entry-point group '{COMMAND_GROUP}'): "
                        f"install the project first, e.g. `make venv`")
    word = next((arg for arg in argv or () if not arg.startswith("-")), None)
    chosen = [entry for entry in registered if entry.name == word] or list(registered)
    for value in dict.fromkeys(entry.value for entry in chosen):
        next(entry for entry in chosen if entry.value == value).load()(subparsers)
    return parser


def interrupt_on_sigterm() -> None:
    """SIGTERM unwinds a command as Ctrl-C does, so its `finally` blocks run: a set that `rosco
    bench` or `rosco experiment` launched is stopped, not left running (it was, when they were
    stopped with `kill`). Commands that own their signals (the launcher) set their own."""
    def interrupt(signum: int, frame: object) -> None:
        raise KeyboardInterrupt
    signal.signal(signal.SIGTERM, interrupt)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    try:
        parser = build_parser(argv)
    except UserError as err:
        print(f"rosco: error: {err}", file=sys.stderr)
        return err.exit_code
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    interrupt_on_sigterm()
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
