"""`rosco ping`: an action round trip to the diagnostics process."""
from __future__ import annotations

import argparse
import time

from lcmtypes import ping_goal_t

from rosco.actions import ActionClient, GoalStatus
from rosco.bus import Bus
from rosco.channels import PING
from rosco.clock import Clock
from rosco.errors import UserError


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("ping", help="round trip of a 'ping' action to the diagnostics process")
    p.add_argument("--count", type=int, default=1, help="number of pings (default 1)")
    p.add_argument("--payload", default="hello", help="text echoed back by the server")
    p.add_argument("--timeout", type=float, default=5.0, help="seconds to wait for a server")
    p.set_defaults(func=run)


def ping(bus: Bus, clock: Clock, count: int = 1, payload: str = "hello",
         timeout: float = 5.0) -> list[tuple[str, float]]:
    """Returns (answer, round trip in ms) per ping; raises UserError when a ping fails."""
    client = ActionClient(bus, clock, PING)
    answers = []
    try:
        for _ in range(count):
            goal = ping_goal_t()
            goal.payload = payload
            started = time.perf_counter()
            handle = client.call(goal, timeout=timeout, server_timeout=timeout)
            rtt_ms = (time.perf_counter() - started) * 1e3
            if handle.status != GoalStatus.SUCCEEDED or handle.result is None:
                status = handle.status.name if handle.status is not None else "no answer"
                raise UserError(f"ping failed: {status} {handle.text}".strip())
            result = handle.result
            answers.append((f"'{result.payload}' from {result.server_name} (pid {result.pid})", rtt_ms))
    finally:
        client.close()
    return answers


def run(args: argparse.Namespace) -> int:
    with Bus("rosco-ping") as bus:
        clock = Clock(bus)
        for answer, rtt_ms in ping(bus, clock, args.count, args.payload, args.timeout):
            print(f"ping: {answer} in {rtt_ms:.2f} ms")
    return 0
