"""`rosco frames`: the frame tree heard on `tf`, with each edge's age."""
from __future__ import annotations

import argparse
import json
import time

from rosco.bus import Bus
from rosco.clock import Clock
from rosco.errors import UserError
from rosco.frames import TransformBuffer


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("frames", help="print the frame tree heard on tf")
    p.add_argument("--listen", type=float, default=2.0, help="seconds to listen (default 2)")
    p.add_argument("--json", action="store_true", help="print JSON: child -> parent, age, static")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    with Bus("rosco-frames") as bus:
        clock = Clock(bus)
        buffer = TransformBuffer(bus, clock)
        time.sleep(args.listen)  # a CLI listening window, in wall time on purpose
        frames, now = buffer.frames(), clock.now()
    if not frames:
        raise UserError(f"no transforms heard on 'tf' within {args.listen:g} s on {bus.url}: "
                        "is robot_state running? (see `rosco ps`)")
    if args.json:
        print(json.dumps({c: {"parent": p, "age_s": round(now - t, 3), "static": s}
                          for c, (p, t, s) in sorted(frames.items())}, indent=2))
        return 0
    children: dict[str, list[str]] = {}
    for child, (parent, _, _) in frames.items():
        children.setdefault(parent, []).append(child)
    roots = sorted(set(children) - set(frames))

    def show(frame: str, depth: int) -> None:
        if frame in frames:
            _, stamp, static = frames[frame]
            note = "static" if static else f"{now - stamp:.2f} s old"
            print(f"{'  ' * depth}{frame}  ({note})")
        else:
            print(f"{'  ' * depth}{frame}")
        for child in sorted(children.get(frame, [])):
            show(child, depth + 1)

    for root in roots:
        show(root, 0)
    return 0
