"""`rosco launch` (start or --check a process set) and `rosco ps` (what the launchers report).

`python -m rosco.launch ...` runs the same two commands without importing the rest of the
`rosco` CLI, which is what `rosco.launch.handle` spawns.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

from lcmtypes import process_status_t

from rosco.bus import lcm_url
from rosco.errors import UserError
from rosco.launch.config import LaunchFileError, embedded_sets, load_launch_set, real_time_factor
from rosco.launch.runner import STATUS_PERIOD_S, Launcher
from rosco.launch.status import StatusListener

# After the first status, listen one more period (plus margin) so every launcher is heard.
PS_SETTLE_S = STATUS_PERIOD_S * 1.2


def register(subparsers: argparse._SubParsersAction) -> None:
    launch = subparsers.add_parser(
        "launch", help="start a process set described in YAML (or --check it)",
        description="Start every process of a launch set, supervise it (respawn, required), and "
                    "stop it all on Ctrl-C. Embedded sets: " + ", ".join(embedded_sets()))
    launch.add_argument("target", metavar="NAME|FILE", help="an embedded set name or a launch file")
    launch.add_argument("--check", action="store_true",
                        help="validate the launch file and exit without starting anything")
    launch.add_argument("--lcm-url", help="LCM URL for the whole set (overrides $LCM_DEFAULT_URL "
                                          "and the file's lcm_url)")
    launch.add_argument("--rtf", type=real_time_factor, metavar="X|max",
                        help="the simulator's speed: X times real time, or 'max' as fast as it can "
                             "(sets $ROSCO_RTF for the set; default: $ROSCO_RTF, else 1)")
    launch.add_argument("--log-dir", type=Path, help="folder for the per-process logs (default: "
                                                     "$ROSCO_HOME/logs/<set>-<YYYYmmdd-HHMMSS>)")
    launch.set_defaults(func=run_launch)

    ps = subparsers.add_parser("ps", help="list the processes the launchers on the bus report")
    ps.add_argument("--json", action="store_true", help="print JSON instead of a table")
    ps.add_argument("--timeout", type=float, default=3.0,
                    help="seconds to listen for a launcher (default 3)")
    ps.add_argument("--lcm-url", help="LCM URL to listen on (default $LCM_DEFAULT_URL)")
    ps.set_defaults(func=run_ps)


def run_launch(args: argparse.Namespace) -> int:
    try:
        launch_set = load_launch_set(args.target)
    except LaunchFileError as err:
        for problem in err.problems:
            print(f"rosco launch: error: {problem}", file=sys.stderr)
        return err.exit_code
    if args.check:
        print(f"ok: {len(launch_set.processes)} processes in launch set '{launch_set.name}' "
              f"({launch_set.source})")
        return 0
    if args.rtf:
        os.environ["ROSCO_RTF"] = args.rtf   # the children inherit it
    return Launcher(launch_set, lcm_url=args.lcm_url, log_dir=args.log_dir).run()


def run_ps(args: argparse.Namespace) -> int:
    url = lcm_url(args.lcm_url)
    listener = StatusListener(url)
    try:
        if not listener.wait_for(lambda: bool(listener.launchers()), args.timeout):
            print(f"rosco ps: no launcher heard on {url} within {args.timeout:g} s; is a set "
                  f"running (rosco launch default) on this LCM URL?", file=sys.stderr)
            return 1
        time.sleep(PS_SETTLE_S)  # listening, not synchronising: hear every launcher once
        launchers = listener.launchers()
    finally:
        listener.close()
    if args.json:
        print(json.dumps([_status_dict(m) for m in launchers], indent=2))
    else:
        print("\n\n".join(status_table(m) for m in launchers))
    return 0


def _status_dict(msg: process_status_t) -> dict:
    fields = ("name", "command", "pid", "state", "exit_code", "restarts", "uptime_s", "required",
              "respawn")
    return {"launch_name": msg.launch_name, "host": msg.host, "launcher_pid": msg.launcher_pid,
            "lcm_url": msg.lcm_url, "log_dir": msg.log_dir,
            "processes": [{f: getattr(p, f) for f in fields} for p in msg.processes]}


def format_uptime(seconds: float) -> str:
    if seconds < 60:
        return f"{seconds:.1f}s"
    if seconds < 3600:
        return f"{int(seconds // 60)}m{int(seconds % 60):02d}s"
    return f"{int(seconds // 3600)}h{int(seconds % 3600 // 60):02d}m"


def status_table(msg: process_status_t) -> str:
    header = ("NAME", "PID", "STATE", "RESTARTS", "UPTIME", "REQUIRED")
    rows = [(p.name, str(p.pid) if p.pid else "-", p.state, str(p.restarts),
             format_uptime(p.uptime_s) if p.pid else "-", "yes" if p.required else "no")
            for p in msg.processes]
    widths = [max(len(row[i]) for row in (header, *rows)) for i in range(len(header))]
    lines = [f"launch set '{msg.launch_name}' on {msg.host} (launcher pid {msg.launcher_pid}, "
             f"{msg.lcm_url}, logs {msg.log_dir})"]
    lines += ["  ".join(cell.ljust(w) for cell, w in zip(row, widths)).rstrip()
              for row in (header, *rows)]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """`python -m rosco.launch`: `launch` and `ps` with the `rosco` CLI's error handling."""
    parser = argparse.ArgumentParser(prog="rosco", description="the ROSCo process launcher")
    register(parser.add_subparsers(dest="command", metavar="COMMAND", required=True))
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except UserError as err:
        print(f"rosco {args.command}: error: {err}", file=sys.stderr)
        return err.exit_code
    except KeyboardInterrupt:
        return 130
