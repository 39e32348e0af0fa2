"""`rosco bench [NAME] [--json]`: run one benchmark, or list them."""
from __future__ import annotations

import argparse
import importlib
import json

from benchmarks import BENCHMARKS
from rosco.errors import UserError


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("bench", help="run a benchmark (no name: list them)")
    p.add_argument("name", nargs="?", help="benchmark to run")
    p.add_argument("--json", action="store_true", help="print only the JSON result")
    p.add_argument("-n", type=int, default=None, help="samples (benchmark's default otherwise)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if not args.name:
        for name, (_, what) in BENCHMARKS.items():
            print(f"{name:<16} {what}")
        return 0
    if args.name not in BENCHMARKS:
        raise UserError(f"no benchmark named '{args.name}'; there are: {', '.join(BENCHMARKS)}")
    module = importlib.import_module(BENCHMARKS[args.name][0])
    result = module.run(n=args.n, quiet=args.json)
    print(json.dumps(result, indent=None if args.json else 2))
    return 0
