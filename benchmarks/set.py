"""How fast the launched set runs next to its simulator alone, and what it costs at rest.

One run, side by side on this machine:
- bridge_rtf: the bridge alone, in this process, every default publisher on (as `bench sim`).
- set_rtf_idle: the default set launched at `--rtf max`, nothing running; sim seconds over
  wall seconds of the sim clock, after the set settled.
- set_rtf_behavior: the same set while the light switch behavior (deployment living_light, the
  robot starting before it) runs again and again; sim over wall time of the runs. Each trial
  is judged by the ground truth: the switch flipped and the room's light changed with it.
- idle_cpu_pct: per process and in total, the set launched at `--rtf 1`, nothing running;
  user + system CPU of the launcher's own children (psutil), in % of one core.
- rss_mb_total: resident memory of those processes, summed, at the end of that window;
  pss_mb_total: the same with each shared page (the libraries' code) divided among the
  processes that map it, what the set really takes from the machine.

Each set runs on its own LCM port ($LCM_DEFAULT_URL if set) with a throw-away ROSCo home.
"""
from __future__ import annotations

import json
import os
import random
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import psutil

from benchmarks.sim import bridge_rtf
from executive.cli import StatusFollower, start_run
from homes.deployments import DeploymentStore, behavior_path
from lcmtypes import ground_truth_t, sim_clock_t
from rosco.bus import Bus
from rosco.clock import SIM_CLOCK_CHANNEL
from rosco.launch.handle import LaunchHandle, launched

DEFAULT_TRIALS = 3
SETTLE_S = 5.0              # wall seconds after every process runs, before measuring
IDLE_WINDOW_S = 20.0
BRIDGE_SIM_S = 10.0
DEPLOYMENT, START_POSE = "living_light", "living_light"
TRIAL_TIMEOUT_S = 300.0     # wall seconds per light switch run
BRIDGE = "sim_bridge"


@dataclass
class SimTime:
    """The newest sim clock heard, with the wall time it was heard at."""

    sim_s: float = -1.0
    wall_s: float = 0.0

    def on_clock(self, msg: sim_clock_t) -> None:
        self.sim_s, self.wall_s = msg.utime / 1e6, time.monotonic()


def _children(handle: LaunchHandle) -> dict[str, psutil.Process]:
    """The set's processes by name, as the launcher reports them (its own children only)."""
    ours = {child.pid: child for child in psutil.Process(handle.pid).children(recursive=True)}
    status = handle.status
    return {info.name: ours[info.pid] for info in (status.processes if status else []) if info.pid in ours}


def _cpu_seconds(procs: dict[str, psutil.Process]) -> dict[str, float]:
    out = {}
    for name, proc in procs.items():
        times = proc.cpu_times()
        out[name] = times.user + times.system
    return out


def _settle(clock: SimTime) -> None:
    """Until the simulator runs (it loads the home after its process reports running), then
    SETTLE_S more, so start-up work is over."""
    deadline = time.monotonic() + 60.0
    while clock.sim_s < 0:
        if time.monotonic() > deadline:
            raise RuntimeError("the launched simulator published no clock within 60 s")
        time.sleep(0.1)    # polling a value set by the bus thread; the deadline bounds it
    time.sleep(SETTLE_S)


def _sim_rate(clock: SimTime, window_s: float) -> float:
    """Sim seconds per wall second over the next `window_s` wall seconds."""
    sim0, wall0 = clock.sim_s, clock.wall_s
    time.sleep(window_s)   # measuring a rate over wall time, not synchronising with anything
    return (clock.sim_s - sim0) / (clock.wall_s - wall0)


def _set(rtf: str, home: Path, tag: str):
    url = os.environ.get("LCM_DEFAULT_URL") or f"udpm://239.255.76.67:{random.randrange(20000, 60000)}?ttl=0"
    env = {"ROSCO_RTF": rtf, "ROSCO_HOME": str(home), "ROSCO_START_POSE": START_POSE, "LCM_DEFAULT_URL": url}
    return launched("default", lcm_url=url, log_dir=home / f"logs-{tag}", env=env, timeout=60.0), url


def _idle_cost(home: Path, quiet: bool) -> dict:
    context, url = _set("1", home, "idle")
    with context as handle, Bus("bench-set", url) as bus:
        clock = SimTime()
        bus.subscribe(SIM_CLOCK_CHANNEL, sim_clock_t, clock.on_clock)
        _settle(clock)
        procs = _children(handle)
        before, wall0 = _cpu_seconds(procs), time.monotonic()
        rtf = _sim_rate(clock, IDLE_WINDOW_S)
        after, wall = _cpu_seconds(procs), time.monotonic() - wall0
        rss = {name: proc.memory_info().rss / 2**20 for name, proc in procs.items()}
        pss = {name: proc.memory_full_info().pss / 2**20 for name, proc in procs.items()}
    cpu = {name: round(100.0 * (after[name] - before[name]) / wall, 1) for name in procs}
    if not quiet:
        print(f"idle at --rtf 1: set at {rtf:.2f}x, CPU {json.dumps(cpu)}, RSS {sum(rss.values()):.0f} MB",
              file=sys.stderr)
    return {"idle_cpu_pct": {**cpu, "total": round(sum(cpu.values()), 1)},
            "idle_cpu_pct_others_total": round(sum(v for k, v in cpu.items() if k != BRIDGE), 1),
            "idle_set_rtf_at_1": round(rtf, 2), "rss_mb": {name: round(mb) for name, mb in rss.items()},
            "rss_mb_total": round(sum(rss.values())), "pss_mb_total": round(sum(pss.values()))}


def _lights(truth: list[ground_truth_t]) -> tuple[bool, bool]:
    first, last = (json.loads(m.lights_json)["living_room"] for m in (truth[0], truth[-1]))
    return first, last


def _fast_set(home: Path, trials: int, quiet: bool) -> dict:
    behavior = behavior_path(DeploymentStore("default").get(DEPLOYMENT).behavior)
    context, url = _set("max", home, "max")
    with context, Bus("bench-set", url) as bus:
        clock = SimTime()
        bus.subscribe(SIM_CLOCK_CHANNEL, sim_clock_t, clock.on_clock)
        truth: list[ground_truth_t] = []
        lock = threading.Lock()

        def on_truth(msg: ground_truth_t) -> None:   # evaluation only: this process judges the trials
            with lock:
                truth.append(msg)
        bus.subscribe("sim/ground_truth", ground_truth_t, on_truth)
        follower = StatusFollower(bus)
        _settle(clock)
        idle = _sim_rate(clock, IDLE_WINDOW_S)
        runs = []
        for trial in range(trials):
            with lock:
                truth.clear()
            sim0, wall0 = clock.sim_s, time.monotonic()
            run_id = start_run(bus, follower, behavior, deployment=DEPLOYMENT)
            outcome = _wait_outcome(follower, run_id)
            wall = time.monotonic() - wall0
            with lock:
                before, after = _lights(truth) if len(truth) > 1 else (None, None)
            runs.append({"trial": trial + 1, "outcome": outcome, "light_changed": before is not None
                         and before != after, "wall_s": round(wall, 1), "sim_s": round(clock.sim_s - sim0, 1)})
            if not quiet:
                print(f"trial {trial + 1}: {outcome}, light {before} -> {after}, {wall:.0f} s wall, "
                      f"{clock.sim_s - sim0:.0f} s sim", file=sys.stderr)
    sim_total, wall_total = sum(r["sim_s"] for r in runs), sum(r["wall_s"] for r in runs)
    return {"set_rtf_idle": round(idle, 2), "set_rtf_behavior": round(sim_total / wall_total, 2),
            "trials": runs, "wall_s_per_trial": round(wall_total / len(runs), 1)}


def _wait_outcome(follower: StatusFollower, run_id: str) -> str:
    deadline = time.monotonic() + TRIAL_TIMEOUT_S
    while time.monotonic() < deadline:
        status = follower.next(1.0)
        if status is not None and status.run_id == run_id and status.state == "idle" and status.last_outcome:
            return status.last_outcome
    return "timed out"


def run(n: int | None = None, quiet: bool = False) -> dict:
    trials = n or DEFAULT_TRIALS
    bridge = bridge_rtf(BRIDGE_SIM_S)
    if not quiet:
        print(f"bridge alone: {bridge:.2f}x real time", file=sys.stderr)
    with tempfile.TemporaryDirectory() as folder:
        home = Path(folder)
        fast = _fast_set(home, trials, quiet)
        idle = _idle_cost(home, quiet)
    cpu = idle["idle_cpu_pct"]
    result = {"benchmark": "set", "bridge_rtf": round(bridge, 2), **fast, **idle}
    result["targets"] = {
        "set_rtf_idle_ge_0_9_bridge_and_5": fast["set_rtf_idle"] >= max(0.9 * bridge, 5.0),
        "set_rtf_behavior_ge_4": fast["set_rtf_behavior"] >= 4.0,
        "idle_cpu_others_le_20": idle["idle_cpu_pct_others_total"] <= 20.0,
        "idle_cpu_bridge_le_100_over_rtf_plus_5": cpu.get(BRIDGE, 1e9) <= 100.0 / bridge + 5.0,
        "rss_le_600_mb": idle["rss_mb_total"] <= 600}
    return result
