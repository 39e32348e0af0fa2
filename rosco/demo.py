"""`rosco demo` (`make demo`): bring up the default set, show it working, take it down cleanly.

Until the executive exists, "working" means: every process of the default set runs,
the simulator's clock and joint states flow, an action round trip reaches the diagnostics
process, `rosco ps` lists them all, and Ctrl-C-style shutdown leaves no process behind.
"""
from __future__ import annotations

import argparse
import sys

import psutil
from lcmtypes import joint_state_t

from rosco.bus import Bus, lcm_url
from rosco.clock import Clock
from rosco.errors import UserError
from rosco.launch.cli import status_table
from rosco.launch.handle import launched
from rosco.ping import ping

PINGS = 5


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("demo", help="launch the default set, show it working, shut it down")
    p.set_defaults(func=run)


def sim_report(bus: Bus, clock: Clock) -> str:
    """Sim time and the joint-state rate over one second of sim time, as heard on the bus."""
    stamps: list[int] = []
    bus.subscribe("joint_states", joint_state_t, lambda m: stamps.append(m.header.utime))
    if not clock.wait_for_sim(10.0):
        raise UserError("the simulator publishes no clock")
    clock.sleep(1.0)
    if len(stamps) < 2:
        raise UserError("the simulator publishes no joint states")
    rate = (len(stamps) - 1) / ((stamps[-1] - stamps[0]) / 1e6)
    return f"sim time {clock.now():.2f} s; joint_states at {rate:.0f} Hz (sim time)"


def run(_args: argparse.Namespace) -> int:
    url = lcm_url()
    print(f"== launching the default process set on {url}", flush=True)
    with launched("default", lcm_url=url, echo=sys.stdout) as launch:
        status = launch.wait_running()
        pids = [p.pid for p in status.processes]
        print("\n== process table (rosco ps)")
        print(status_table(status))
        print(f"\n== {PINGS} action round trips (rosco ping)")
        with Bus("rosco-demo", url) as bus:
            clock = Clock(bus)
            for answer, rtt_ms in ping(bus, clock, PINGS):
                print(f"ping: {answer} in {rtt_ms:.2f} ms")
            print("\n== the simulator")
            print(sim_report(bus, clock))
        print("\n== shutting down (SIGINT to the launcher)", flush=True)
    code = launch.proc.returncode
    left = [pid for pid in pids if psutil.pid_exists(pid)]
    if code != 0 or left:
        print(f"demo: launcher exited with {code}; processes still alive: {left}", file=sys.stderr)
        return 1
    print(f"== clean shutdown: launcher exited 0, none of {len(pids)} process(es) left")
    return 0
