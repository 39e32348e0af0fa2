"""Where the launched set spends its time: py-spy on every process of the default set.

The set is launched on its own port (`ROSCO_RTF`, default max, and nothing running unless
`ROSCO_PROFILE_BEHAVIOR=1`: then the light switch runs during the recording), every child of
the launcher is sampled by `py-spy record` at RATE_HZ for `n` wall seconds (default 15), all at
once, and the result lists per process its CPU share over the window (psutil), the functions
with the most samples on top of the stack ("self") and the ones most often anywhere on it
("total"), with idle waits (select, sleep, lock waits) left out. The raw flame-graph input
(`collapsed` format) stays in $ROSCO_PROFILE_DIR when that is set.
See docs/performance.md for how to read it.
"""
from __future__ import annotations

import collections
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks.set import DEPLOYMENT, SimTime, _children, _settle, _set
from executive.cli import StatusFollower, start_run
from homes.deployments import DeploymentStore, behavior_path
from lcmtypes import sim_clock_t
from rosco.bus import Bus
from rosco.clock import SIM_CLOCK_CHANNEL
from rosco.errors import UserError

DEFAULT_SECONDS = 15
RATE_HZ = 50
TOP = 8
# Frames that mean "waiting, not working": a sample whose leaf is one of these is idle.
IDLE_LEAVES = ("select", "poll", "sleep", "wait", "acquire", "_wait_for_tstate_lock", "epoll", "recv",
               "handle_timeout", "accept", "read")


def _py_spy() -> str:
    found = shutil.which("py-spy") or str(Path(sys.executable).with_name("py-spy"))
    if not Path(found).exists():
        raise UserError("py-spy is not installed: `.venv/bin/pip install py-spy` (it is in the 'test' extra that make installs)")
    return found


def _frame_name(frame: str) -> str:
    """'render (sim_bridge/camera.py:120)' -> 'sim_bridge/camera.py:render'."""
    name, _, where = frame.partition(" (")
    path = where.split(":")[0]
    return f"{Path(path).name}:{name}" if path else name


def summarize(collapsed: str) -> dict:
    """Top self and total frames of a py-spy collapsed profile, idle leaves left out."""
    own, anywhere = collections.Counter(), collections.Counter()
    busy = idle = 0
    for line in collapsed.splitlines():
        stack, _, count = line.rpartition(" ")
        if not stack or not count.isdigit():
            continue
        frames = [_frame_name(f) for f in stack.split(";") if "(" in f]
        if not frames or frames[-1].split(":")[-1].startswith(IDLE_LEAVES):
            idle += int(count)
            continue
        busy += int(count)
        own[frames[-1]] += int(count)
        for frame in set(frames):
            anywhere[frame] += int(count)

    def share(counter: collections.Counter) -> list[list]:
        return [[frame, round(100.0 * n / busy, 1)] for frame, n in counter.most_common(TOP)] if busy else []
    return {"busy_samples": busy, "idle_samples": idle, "self_pct_of_busy": share(own),
            "total_pct_of_busy": share(anywhere)}


def run(n: int | None = None, quiet: bool = False) -> dict:
    seconds = n or DEFAULT_SECONDS
    spy = _py_spy()
    rtf = os.environ.get("ROSCO_RTF", "max")
    with tempfile.TemporaryDirectory() as folder:
        out = Path(os.environ.get("ROSCO_PROFILE_DIR") or folder)
        out.mkdir(parents=True, exist_ok=True)
        context, url = _set(rtf, Path(folder), "profile")
        with context as handle, Bus("bench-profile", url) as bus:
            clock = SimTime()
            bus.subscribe(SIM_CLOCK_CHANNEL, sim_clock_t, clock.on_clock)
            _settle(clock)
            behaving = os.environ.get("ROSCO_PROFILE_BEHAVIOR") == "1"
            if behaving:
                follower = StatusFollower(bus)
                start_run(bus, follower, behavior_path(DeploymentStore("default").get(DEPLOYMENT).behavior),
                          deployment=DEPLOYMENT)
            procs = _children(handle)
            cpu0 = {name: sum(p.cpu_times()[:2]) for name, p in procs.items()}
            sim0, wall0 = clock.sim_s, time.monotonic()
            spies = {name: subprocess.Popen([spy, "record", "--pid", str(p.pid), "--duration", str(seconds),
                                             "--rate", str(RATE_HZ), "--format", "raw", "--nonblocking",
                                             "--output", str(out / f"{name}.txt")],
                                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
                     for name, p in procs.items()}
            errors = {name: s.communicate(timeout=seconds + 60)[1] for name, s in spies.items()}
            wall = time.monotonic() - wall0
            cpu = {name: round(100.0 * (sum(p.cpu_times()[:2]) - cpu0[name]) / wall, 1) for name, p in procs.items()}
            sim_rtf = (clock.sim_s - sim0) / wall
        result = {"benchmark": "profile", "rtf": rtf, "behavior": DEPLOYMENT if behaving else None,
                  "seconds": round(wall, 1), "set_rtf": round(sim_rtf, 2), "processes": {}}
        for name in procs:
            path = out / f"{name}.txt"
            if not path.exists():
                result["processes"][name] = {"cpu_pct": cpu[name], "error": errors[name].strip()[-300:]}
                continue
            result["processes"][name] = {"cpu_pct": cpu[name], **summarize(path.read_text())}
            if not quiet:
                print(f"{name}: {cpu[name]} % CPU; self: {result['processes'][name]['self_pct_of_busy'][:4]}",
                      file=sys.stderr)
    return result
