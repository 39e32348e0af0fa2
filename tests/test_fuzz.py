"""Garbage on every channel a process listens to is dropped with a warning; the process lives on.

The services (arm, gripper, base) run against a simulator, so that afterwards they can show they
still serve by finishing a real goal; the garbage reaches the simulator too, on the channels the
two share (clock, run_stop, ...).
"""
from __future__ import annotations

import math
import random
import subprocess
import threading
import time
from dataclasses import dataclass, field
from typing import Callable

import pytest
from lcmtypes import (action_goal_t, gripper_goal_t, joint_command_t, joint_state_t, ping_goal_t,
                      process_status_t, snapshot_goal_t, spine_goal_t, tactile_t, twist_t)

from rosco.actions import ActionClient, GoalStatus
from rosco.bus import Bus
from rosco.channels import (ACTIONS, GRIPPER, NAVIGATE_REFINED, PING, SNAPSHOT, SPINE, ActionSpec,
                            subscribed_by)
from services.base.client import navigate_goal
from rosco.clock import Clock
from tests.support import wait_for


def garbage(rng: random.Random, channel_type: type) -> list[bytes]:
    """Random bytes, truncated or absurd messages of the right type, and other types' messages."""
    valid = channel_type().encode()
    other = tactile_t()
    other.side = "left"
    return [b"", bytes(rng.getrandbits(8) for _ in range(rng.randrange(1, 300))),
            valid[: rng.randrange(8, max(9, len(valid)))], valid[:8] + b"\xff" * 16,
            other.encode(), process_status_t().encode()]


def nonsense_commands() -> list[tuple[str, bytes]]:
    """Well-formed commands with values no robot should act on."""
    joints = joint_command_t()
    joints.n, joints.name = 1, ["l_shoulder_pan_joint"]
    joints.position, joints.velocity, joints.max_effort = [math.nan], [0.0], [1.0]
    short = joint_command_t()
    short.n, short.name, short.position = 2, ["a", "b"], [0.0, 0.0]
    short.velocity, short.max_effort = [0.0, 0.0], [0.0, 0.0]
    short_bytes = bytearray(short.encode())
    twist = twist_t()
    twist.linear = [math.inf, 0.0, 0.0]
    return [("joint_command", joints.encode()), ("joint_command", bytes(short_bytes)),
            ("base/cmd_vel", twist.encode())]


@dataclass
class Target:
    process: str
    args: list[str]
    action: ActionSpec
    goal: Callable[[], object]
    check: Callable[[object], bool]
    needs: list[list[str]] = field(default_factory=list)    # started first, not fuzz-checked


def ping_goal() -> ping_goal_t:
    goal = ping_goal_t()
    goal.payload = "still alive?"
    return goal


def snapshot_goal() -> snapshot_goal_t:
    goal = snapshot_goal_t()
    goal.camera = "head_rgbd"
    return goal


def spine_goal() -> spine_goal_t:
    goal = spine_goal_t()
    goal.height = 0.0           # where the torso starts: done at once
    return goal


def gripper_goal() -> gripper_goal_t:
    goal = gripper_goal_t()
    goal.side, goal.gap = "left", 0.05
    return goal


SIMULATOR = ["-m", "sim_bridge", "--rtf", "1.0"]
TARGETS = [
    Target("diagnostics", ["-m", "services.diagnostics"], PING, ping_goal,
           lambda result: result.payload == "still alive?"),
    Target("sim_bridge", SIMULATOR, SNAPSHOT, snapshot_goal,
           lambda result: result.rgb.size > 0),
    Target("arm", ["-m", "services.arm"], SPINE, spine_goal,
           lambda result: abs(result.height) < 0.005, needs=[SIMULATOR]),
    Target("gripper", ["-m", "services.gripper"], GRIPPER, gripper_goal,
           lambda result: abs(result.gap - 0.05) < 0.005 and not result.holding, needs=[SIMULATOR]),
    Target("base", ["-m", "services.base"], NAVIGATE_REFINED, lambda: navigate_goal(0.0, 0.0, 0.0, "base_footprint"),
           lambda result: result.position_error < 0.01, needs=[SIMULATOR]),
]


@pytest.mark.parametrize("target", TARGETS, ids=lambda t: t.process)
def test_every_subscribed_channel_survives_fuzzing(processes, target: Target):
    for args in target.needs:
        processes.python(*args, stderr=subprocess.DEVNULL)
    if target.needs:
        with Bus("fuzz-setup") as bus:
            assert Clock(bus).wait_for_sim(60), "the simulator never came up"
    proc = processes.python(*target.args, stderr=subprocess.PIPE, text=True)
    stderr_lines: list[str] = []
    reader = threading.Thread(target=lambda: stderr_lines.extend(proc.stderr), daemon=True)
    reader.start()
    rng = random.Random(1234)
    channels = subscribed_by(target.process)
    assert channels, f"the registry lists no channel that {target.process} subscribes to"
    with Bus("fuzzer") as bus:
        # Every action server of the process up, so that each of their channels hears the garbage.
        clock = Clock(bus)
        clients = {spec.name: ActionClient(bus, clock, spec) for spec in ACTIONS if spec.server == target.process}
        assert all(c.wait_for_server(30) for c in clients.values()), f"{target.process} never came up"
        client = clients[target.action.name]
        for _ in range(5):
            for channel in channels + target.action.channels():
                for data in garbage(rng, channel.type):
                    bus.publish_raw(channel.name, data)
        # A channel the simulator also feeds (clock, joint states, ...) can drop a burst of garbage
        # in a full queue while the process is stalled: again, until its warning shows.
        def warned(channel) -> bool:
            return any(f"channel '{channel.name}'" in line for line in list(stderr_lines))
        deadline = time.monotonic() + 10.0
        while not wait_for(lambda: all(warned(c) for c in channels), 0.2) and time.monotonic() < deadline:
            for channel in [c for c in channels if not warned(c)]:
                for data in garbage(rng, channel.type):
                    bus.publish_raw(channel.name, data)
        for name, data in nonsense_commands():
            bus.publish_raw(name, data)
        # A well-formed envelope whose payload is not the action's goal is rejected, not fatal.
        bad_payload = action_goal_t()
        bad_payload.goal_id, bad_payload.server_id = "bad-payload", client.live_server()
        bad_payload.goal = b"\x00" * 12
        bad_payload.size = len(bad_payload.goal)
        bus.publish(target.action.channel("goal"), bad_payload)
        for c in clients.values():
            c.close()
    # Still serving? Asked on a fresh connection, so the garbage queued on ours cannot crowd out the answer.
    with Bus("after-fuzz") as bus:
        client = ActionClient(bus, Clock(bus), target.action, lost_timeout=5.0)
        handle = client.call(target.goal(), timeout=30, server_timeout=30)
        assert handle.status is GoalStatus.SUCCEEDED, handle
        assert target.check(handle.result)
        if target.process == "sim_bridge":
            states: list[joint_state_t] = []
            bus.subscribe("joint_states", joint_state_t, states.append)
            assert wait_for(lambda: len(states) > 10, 10)
            assert all(math.isfinite(q) for q in states[-1].position), "a bad command reached the physics"
        client.close()
    assert proc.poll() is None, f"the fuzzed {target.process} died"
    processes.stop_all()
    reader.join(5)
    for channel in channels:
        assert warned(channel), f"no warning named {channel.name}"
    warnings = [line for line in stderr_lines if "dropped a message" in line]
    assert len(warnings) <= 2 * len(channels + target.action.channels()), "warnings are not rate-limited"
