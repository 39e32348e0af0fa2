"""Raw LCM ping-pong vs. a no-op action round trip, between two processes over udpm.

The parent times each round trip; the child echoes raw pings and serves the
no-op action twice: answered inline on its handler thread (like the raw echo),
and executed on a worker thread (the path of every motion action). All paths
wake the timing thread the same way (handler thread sets an event), so the
differences are the action layer's own costs.
"""
from __future__ import annotations

import os
import random
import subprocess
import sys
import threading
import time

import numpy as np

from lcmtypes import empty_t, ping_goal_t
from rosco.actions import ActionClient, ActionServer, GoalStatus
from rosco.bus import Bus
from rosco.channels import BENCH_NOOP, BENCH_NOOP_THREADED
from rosco.clock import Clock
from rosco.errors import UserError
from rosco.process import ProcessContext

DEFAULT_N = 2000
WARMUP = 200
BLOCK = 100


def serve() -> None:
    """The child: pong every raw ping, serve the no-op action, until SIGINT."""
    ctx = ProcessContext("bench-server")
    ctx.bus.subscribe_raw("bench/ping", lambda _chan, data: ctx.bus.publish_raw("bench/pong", data))
    server = ActionServer(ctx.bus, ctx.clock, BENCH_NOOP, lambda _h: empty_t(), inline=True).start()
    threaded = ActionServer(ctx.bus, ctx.clock, BENCH_NOOP_THREADED, lambda _h: empty_t()).start()
    print("READY", flush=True)
    ctx.spin()
    server.close()
    threaded.close()
    ctx.close()


def _percentiles(samples_s: list[float]) -> tuple[float, float]:
    us = np.asarray(samples_s) * 1e6
    return float(np.percentile(us, 50)), float(np.percentile(us, 99))


def _interleaved_rtts(bus: Bus, client: ActionClient, threaded_client: ActionClient,
                      n: int) -> dict[str, list[float]]:
    """Round trips of the three kinds in alternating blocks, so each kind sees the same machine.

    Measured as three long phases, a change of the machine's state between them (another
    process waking, a frequency change) moved the ratio by +-0.5 from run to run. Within a
    block the kind runs back to back, as it did in its phase (its code stays in the caches;
    alternating every round trip would evict it and slow the raw path most).
    """
    pong = threading.Event()
    bus.subscribe_raw("bench/pong", lambda _c, _d: pong.set())
    payload, goal = ping_goal_t().encode(), empty_t()

    def raw() -> None:
        pong.clear()
        bus.publish_raw("bench/ping", payload)
        if not pong.wait(2.0):
            raise UserError("benchmark server stopped answering raw pings")

    def action(on: ActionClient) -> None:
        handle = on.send_goal(goal, server_timeout=5.0)
        if not handle.wait(2.0) or handle.status != GoalStatus.SUCCEEDED:
            raise UserError(f"no-op action failed: {handle}")

    kinds = {"raw": raw, "action": lambda: action(client), "threaded": lambda: action(threaded_client)}
    samples: dict[str, list[float]] = {kind: [] for kind in kinds}
    for _ in range(WARMUP):
        for round_trip in kinds.values():
            round_trip()
    while len(samples["raw"]) < n:
        block = min(BLOCK, n - len(samples["raw"]))
        for kind, round_trip in kinds.items():
            for _ in range(block):
                start = time.perf_counter()
                round_trip()
                samples[kind].append(time.perf_counter() - start)
    return samples


def run(n: int | None = None, quiet: bool = False) -> dict:
    n = n or DEFAULT_N
    # A private port unless the caller chose a bus, so a running system is not disturbed.
    url = os.environ.get("LCM_DEFAULT_URL") or \
        f"udpm://239.255.76.67:{random.randrange(20000, 60000)}?ttl=0"
    env = dict(os.environ, LCM_DEFAULT_URL=url, PYTHONUNBUFFERED="1", ROSCO_CLOCK="wall")
    child = subprocess.Popen([sys.executable, "-m", "benchmarks.action_latency", "--serve"],
                             env=env, stdout=subprocess.PIPE, text=True, start_new_session=True)
    try:
        if child.stdout.readline().strip() != "READY":
            raise UserError("the benchmark server process did not start")
        with Bus("bench-client", url) as bus:
            clock = Clock(bus, "wall")
            client = ActionClient(bus, clock, BENCH_NOOP)
            threaded_client = ActionClient(bus, clock, BENCH_NOOP_THREADED)
            if not (client.wait_for_server(5.0) and threaded_client.wait_for_server(5.0)):
                raise UserError("the benchmark's action servers never showed up")
            samples = _interleaved_rtts(bus, client, threaded_client, n)
            client.close()
            threaded_client.close()
    finally:
        child.terminate()
        child.wait(10)
    raw_p50, raw_p99 = _percentiles(samples["raw"])
    act_p50, act_p99 = _percentiles(samples["action"])
    threaded_p50, threaded_p99 = _percentiles(samples["threaded"])
    return {"benchmark": "action-latency", "n": n, "lcm_url": url,
            "raw_lcm_rtt_us_p50": round(raw_p50, 1), "raw_lcm_rtt_us_p99": round(raw_p99, 1),
            "action_rtt_us_p50": round(act_p50, 1), "action_rtt_us_p99": round(act_p99, 1),
            "action_over_raw_p50": round(act_p50 / raw_p50, 2),
            "threaded_action_rtt_us_p50": round(threaded_p50, 1),
            "threaded_action_rtt_us_p99": round(threaded_p99, 1),
            "threaded_action_over_raw_p50": round(threaded_p50 / raw_p50, 2),
            "target_action_p50_le_2x_raw": act_p50 <= 2 * raw_p50,
            "target_action_p99_le_2ms": act_p99 <= 2000.0}


if __name__ == "__main__" and "--serve" in sys.argv:
    serve()
