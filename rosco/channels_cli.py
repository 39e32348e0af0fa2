"""`rosco channels`: the channel registry as a table or JSON."""
from __future__ import annotations

import argparse
import json

from rosco.channels import all_channels


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("channels", help="list every LCM channel: type, publisher, rate")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    rows = [{"channel": c.name, "type": c.type_name, "publisher": c.publisher,
             "rate_hz": c.rate_hz, "subscribers": list(c.subscribers), "description": c.description}
            for c in all_channels()]
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    widths = [max(len(r["channel"]) for r in rows), max(len(r["type"]) for r in rows),
              max(len(r["publisher"]) for r in rows)]
    print(f"{'CHANNEL':<{widths[0]}}  {'TYPE':<{widths[1]}}  {'PUBLISHER':<{widths[2]}}  RATE")
    for c in all_channels():
        print(f"{c.name:<{widths[0]}}  {c.type_name:<{widths[1]}}  {c.publisher:<{widths[2]}}  {c.rate_text}")
    return 0
