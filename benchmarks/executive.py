"""The executive's own cost: a 1,000-node behavior of no-op nodes, against a bare `transitions` machine.

transition_us_p50: per transition of our executive (node task, engine thread, `transitions`
trigger, status message of the changed node published on LCM); raw_transitions_us_p50: the
same 1,000-state chain in a bare `transitions` Machine in the same run; load_ms_1000:
validate + compile the 1,000-node behavior. stop_ms_p50: an executive process running a
sleep three machines deep; `stop` sent over LCM -> the status saying the top machine was
preempted, as `rosco stop` and `rosco status` see it (wall time; target 100 ms).
"""
from __future__ import annotations

import os
import random
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml
from transitions import Machine

from benchmarks import processes
from executive.behavior import load_behavior
from executive.cli import StatusFollower, start_run
from executive.engine import Executor
from executive.services import Services
from executive.service import COMMAND_CHANNEL, _as_msg
from lcmtypes import executive_command_t, executive_status_t
from rosco.bus import Bus
from rosco.clock import Clock
from rosco.errors import UserError

NODES = 1000
STOPS = 10
STATUS_WAIT_S = 10.0


def chain(n: int) -> dict:
    """n `sleep 0 s` nodes in a row: the cheapest real block."""
    states = {f"n{i}": {"block": "sleep", "params": {"seconds": 0},
                        "transitions": {"succeeded": f"n{i + 1}" if i + 1 < n else "succeeded",
                                        "aborted": "aborted"}} for i in range(n)}
    return {"format": 1, "name": f"chain_{n}", "start": "n0", "states": states}


def _raw_transitions_us(n: int) -> list[float]:
    class Model:
        pass

    model = Model()
    names = [f"n{i}" for i in range(n)] + ["done"]
    Machine(model=model, states=names, initial="n0", auto_transitions=False,
            transitions=[{"trigger": f"n{i}:succeeded", "source": f"n{i}", "dest": names[i + 1]} for i in range(n)])
    samples = []
    for i in range(n):
        start = time.perf_counter()
        model.trigger(f"n{i}:succeeded")
        samples.append((time.perf_counter() - start) * 1e6)
    return samples


def nested_sleep(folder: Path) -> Path:
    """outer -> middle -> inner: a one-minute sleep three machines deep."""
    for name, state in (("inner", {"block": "sleep", "params": {"seconds": 60}}),
                        ("middle", {"block": "state_machine", "params": {"file": "inner.yaml"}}),
                        ("outer", {"block": "state_machine", "params": {"file": "middle.yaml"}})):
        doc = {"format": 1, "name": name, "start": "deep",
               "states": {"deep": {**state, "transitions": {"succeeded": "succeeded", "aborted": "aborted"}}}}
        (folder / f"{name}.yaml").write_text(yaml.safe_dump(doc))
    return folder / "outer.yaml"


def _next_status(follower: StatusFollower, run_id: str, until) -> executive_status_t:
    deadline = time.monotonic() + STATUS_WAIT_S
    while time.monotonic() < deadline:
        status = follower.next(0.5)
        if status is not None and status.run_id == run_id and until(status):
            return status
    raise UserError(f"the executive did not report the expected state within {STATUS_WAIT_S:g} s")


def _stop_ms(folder: Path, stops: int) -> list[float]:
    """Wall ms from sending `stop` to hearing the top machine preempted, one run per stop."""
    behavior = nested_sleep(folder)
    samples = []
    # The behavior lives in a temporary folder: the executive may read it only if told so.
    env = {"ROSCO_CLOCK": "wall", "ROSCO_BEHAVIOR_PATH": str(folder.resolve())}
    with processes.private_set([["-m", "executive"]], env=env) as url, \
            Bus("bench-stop", url) as bus:
        follower = StatusFollower(bus)
        for _ in range(stops):
            run_id = start_run(bus, follower, behavior)
            _next_status(follower, run_id, lambda s: s.active_path == "deep/deep/deep")
            stop = executive_command_t()
            stop.command = "stop"
            sent = time.perf_counter()
            bus.publish(COMMAND_CHANNEL, stop)
            _next_status(follower, run_id, lambda s: any(
                node.path == "deep" and node.outcome == "preempted" for node in s.nodes))
            samples.append((time.perf_counter() - sent) * 1e3)
            _next_status(follower, run_id, lambda s: s.state == "idle")
    return samples


def run(n: int | None = None, quiet: bool = False) -> dict:
    n = n or NODES
    url = os.environ.get("LCM_DEFAULT_URL") or f"udpm://239.255.76.67:{random.randrange(20000, 60000)}?ttl=0"
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "chain.yaml"
        path.write_text(yaml.safe_dump(chain(n)))
        with Bus("bench-executive", url) as bus:
            services = Services(bus, Clock(bus, "wall"))
            started = time.perf_counter()
            behavior = load_behavior(path)
            Executor(behavior, services)
            load_ms = (time.perf_counter() - started) * 1e3
            done_at: list[float] = []
            status = executive_status_t()

            def on_status(_executor: Executor, node) -> None:
                if node is None:
                    return
                status.nodes, status.n, status.complete = [_as_msg(node)], 1, False
                bus.publish("executive/status", status)
                if node.status == "done":
                    done_at.append(time.perf_counter())

            executor = Executor(behavior, services, on_status=on_status)
            run_started = time.perf_counter()
            outcome = executor.run()
            total_s = time.perf_counter() - run_started
            services.close()
        stop_ms = _stop_ms(Path(tmp), STOPS)
    per_transition = np.diff(done_at) * 1e6
    raw = _raw_transitions_us(n)
    return {"benchmark": "executive", "nodes": n, "outcome": outcome,
            "transition_us_p50": round(float(np.percentile(per_transition, 50)), 1),
            "transition_us_p99": round(float(np.percentile(per_transition, 99)), 1),
            "raw_transitions_us_p50": round(float(np.percentile(raw, 50)), 1),
            "run_s": round(total_s, 3), "load_ms_1000": round(load_ms, 1) if n == NODES else None,
            "load_ms": round(load_ms, 1),
            "stop_ms_p50": round(float(np.percentile(stop_ms, 50)), 1),
            "stop_ms_max": round(float(np.max(stop_ms)), 1),
            "target_overhead_le_1ms": float(np.percentile(per_transition, 50)) - float(np.percentile(raw, 50)) <= 1000,
            "target_load_lt_1s": load_ms < 1000,
            "target_stop_le_100ms": float(np.max(stop_ms)) <= 100}
