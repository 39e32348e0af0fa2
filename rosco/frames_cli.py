"""`rosco frames`: the frame tree heard on `tf`, with each edge's age."""
from __future__ import annotations

import argparse
import json
import os
import time

from lcmtypes import watch_tags_t

from rosco.bus import Bus
from rosco.channels import WATCH_TAGS_CHANNEL
from rosco.clock import Clock
from rosco.errors import UserError
from rosco.frames import TransformBuffer


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("frames", help="print the frame tree heard on tf")
    p.add_argument("--listen", type=float, default=2.0, help="seconds to listen (default 2)")
    p.add_argument("--json", action="store_true", help="print JSON: child -> parent, age, static")
    p.add_argument("--watch-tags", action="store_true",
                   help="while listening, ask perception to look for tags (it looks only when asked), "
                        "so the tag and task frames in view show up live")
    p.set_defaults(func=run)


def _watch_tags(bus: Bus, clock: Clock, seconds: float) -> None:
    """A watch for every tag lasting `seconds` of sim time (0 ends it)."""
    msg = watch_tags_t()
    msg.header.utime, msg.requester, msg.duration_s = clock.now_utime(), f"rosco-frames-{os.getpid()}", seconds
    bus.publish(WATCH_TAGS_CHANNEL, msg)


def run(args: argparse.Namespace) -> int:
    with Bus("rosco-frames") as bus:
        clock = Clock(bus)
        buffer = TransformBuffer(bus, clock)
        if args.watch_tags:
            _watch_tags(bus, clock, 10.0 * args.listen + 5.0)   # sim seconds, for a sim up to 10x real time
        try:
            time.sleep(args.listen)  # a CLI listening window, in wall time on purpose
        finally:
            if args.watch_tags:
                _watch_tags(bus, clock, 0.0)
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
