"""Garbage on every channel a process listens to is dropped with a warning; the process lives on."""
from __future__ import annotations

import random
import subprocess
import threading

from lcmtypes import action_goal_t, ping_goal_t, process_status_t, tactile_t

from rosco.actions import ActionClient, GoalStatus
from rosco.bus import Bus
from rosco.channels import PING, subscribed_by
from rosco.clock import Clock
from tests.support import wait_for


def garbage(rng: random.Random, fingerprint_of: list[bytes]) -> list[bytes]:
    """Random bytes, truncated valid messages, and other types' messages."""
    out = [b"", bytes(rng.getrandbits(8) for _ in range(rng.randrange(1, 300)))]
    for valid in fingerprint_of:
        out.append(valid[: rng.randrange(8, max(9, len(valid)))])   # right type, cut short
        out.append(valid[:8] + b"\xff" * 16)                           # right type, absurd lengths
    other = tactile_t()
    other.side = "left"
    out.append(other.encode())
    out.append(process_status_t().encode())
    return out


def valid_samples(channel_type: type) -> list[bytes]:
    return [channel_type().encode()]


def test_every_subscribed_channel_survives_fuzzing(processes):
    server = processes.python("-m", "services.diagnostics", stderr=subprocess.PIPE, text=True)
    stderr_lines: list[str] = []
    reader = threading.Thread(target=lambda: stderr_lines.extend(server.stderr), daemon=True)
    reader.start()
    rng = random.Random(1234)
    with Bus("fuzzer") as bus:
        client = ActionClient(bus, Clock(bus), PING)
        assert client.wait_for_server(10), "diagnostics never came up"
        targets = subscribed_by("diagnostics") + PING.channels()  # server side and client side
        for _ in range(5):
            for channel in targets:
                for data in garbage(rng, valid_samples(channel.type)):
                    bus.publish_raw(channel.name, data)
        # A well-formed envelope whose payload is not a ping goal is rejected, not fatal.
        bad_payload = action_goal_t()
        bad_payload.goal_id.id, bad_payload.server_id = "bad-payload", client.live_server()
        bad_payload.goal = b"\x00" * 12
        bad_payload.size = len(bad_payload.goal)
        bus.publish(PING.channel("goal"), bad_payload)

        goal = ping_goal_t()
        goal.payload = "still alive?"
        handle = client.call(goal, timeout=5)
        assert handle.status is GoalStatus.SUCCEEDED and handle.result.payload == "still alive?"
        client.close()
    assert server.poll() is None, "the fuzzed process died"
    processes.stop_all()
    reader.join(5)
    for channel in subscribed_by("diagnostics"):
        assert wait_for(lambda: any(f"channel '{channel.name}'" in line for line in stderr_lines), 1), \
            f"no warning named {channel.name}"
    warnings = [line for line in stderr_lines if "dropped a message" in line]
    assert len(warnings) <= 2 * len(targets), "warnings are not rate-limited"
