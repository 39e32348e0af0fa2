"""Outcomes that say what happened (issue 13): a skipped waypoint is not a success, and the
run's output carries each node's reason, what the robot said and the reading that decided.

The blocks talk to a real action server over LCM here; it answers as the arm would, with the
result of a swipe, so that the block's judgement of that result is what is tested."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Iterator

import pytest

from executive.behavior import load_behavior
from executive.blocks.gripper_event import event_reading
from executive.cli import run_summary
from executive.engine import run_node
from executive.services import Services
from lcmtypes import (
    arm_waypoints_result_t,
    executive_status_t,
    gripper_event_t,
    node_status_t,
    velocity_priority_result_t,
)
from rosco.actions import ActionServer
from rosco.bus import Bus
from rosco.channels import VELOCITY_PRIORITY
from rosco.clock import Clock

SWIPE = """
format: 1
name: swipe_test
start: swipe
states:
  swipe:
    block: velocity_priority
    params:
      frame: base_footprint
      allow_skipped: {allow}
      waypoints:
        - {{arm: right, x: 0.5, z: 1.1, time: 1.0}}
        - {{arm: right, x: 0.6, z: 1.1, time: 1.0}}
        - {{arm: right, x: 0.6, z: 1.0, time: 1.0}}
        - {{arm: right, x: 0.5, z: 1.0, time: 1.0}}
    transitions: {{succeeded: succeeded, aborted: aborted}}
"""


@pytest.fixture
def bus() -> Iterator[Bus]:
    with Bus("honest-outcomes-test") as b:
        yield b


@pytest.fixture
def services(bus: Bus) -> Iterator[Services]:
    s = Services(bus)
    yield s
    s.close()


def swipe(tmp_path: Path, bus: Bus, services: Services, skipped: list[int], allow: int) -> tuple[str, str]:
    """Runs the swipe node against an arm/velocity_priority server whose swipe skips `skipped`
    (0-based) of 4 waypoints: (outcome, reason)."""
    def execute(handle):
        arm = arm_waypoints_result_t()
        arm.arm, arm.reached = "right", 4 - len(skipped)
        arm.skipped, arm.n_skipped = list(skipped), len(skipped)
        arm.position_error, arm.angle_error = 0.021, math.radians(2.6)
        result = velocity_priority_result_t()
        result.arms, result.n = [arm], 1
        return result

    path = tmp_path / "swipe_test.yaml"
    path.write_text(SWIPE.format(allow=allow))
    server = ActionServer(bus, Clock(bus), VELOCITY_PRIORITY, execute).start()
    try:
        return run_node(load_behavior(path).machine.states["swipe"], "swipe", services)
    finally:
        server.close()


def test_a_skipped_waypoint_aborts_the_swipe_and_says_which(tmp_path, bus, services):
    """Regression: light_switch said `succeeded` while the log said `skipped waypoints [2, 3]`."""
    outcome, reason = swipe(tmp_path, bus, services, skipped=[3], allow=0)
    assert outcome == "aborted"
    assert "right arm skipped waypoint 4 of 4, ended 2.1 cm and 2.6 deg from the last" in reason
    assert "allow_skipped is 0: something blocked the arm, or a waypoint is out of its reach" in reason


def test_allow_skipped_accepts_a_skip_and_the_outcome_still_counts_it(tmp_path, bus, services):
    assert swipe(tmp_path, bus, services, skipped=[3], allow=1) == \
        ("succeeded", "right arm skipped waypoint 4 of 4, ended 2.1 cm and 2.6 deg from the last")


def test_a_swipe_that_reached_every_waypoint_succeeds_and_says_so(tmp_path, bus, services):
    outcome, reason = swipe(tmp_path, bus, services, skipped=[], allow=0)
    assert outcome == "succeeded" and reason.startswith("right arm reached all 4 waypoints")


def test_speak_reports_what_it_said(tmp_path, services):
    path = tmp_path / "hello.yaml"
    path.write_text("""
format: 1
name: hello
start: say
states:
  say: {block: speak, params: {text: "the drawer is open"}, transitions: {succeeded: succeeded, aborted: aborted}}
""")
    outcome, reason = run_node(load_behavior(path).machine.states["say"], "say", services)
    assert outcome == "succeeded" and reason.startswith('said "the drawer is open"')


def test_a_detected_event_reads_as_the_detector_saw_it():
    bump = gripper_event_t()
    bump.side, bump.kind, bump.magnitude, bump.threshold = "right", "bump", 35.21, 30.0
    assert event_reading(bump) == "bump 35.2 m/s2 > 30 on the right gripper"
    contact = gripper_event_t()
    contact.side, contact.kind, contact.magnitude, contact.threshold = "left", "contact", 4.26, 1.5
    contact.finger = "left_finger"
    assert event_reading(contact) == "contact 4.3 N > 1.5 on the left gripper (left finger)"


def status_of(outcome: str, reason: str, nodes: list[tuple[str, str, float]]) -> executive_status_t:
    status = executive_status_t()
    status.behavior, status.state, status.last_outcome, status.reason = "light_switch", "idle", outcome, reason
    for path, node_outcome, duration in nodes:
        node = node_status_t()
        node.path, node.status, node.outcome, node.duration_s = path, "done", node_outcome, duration
        status.nodes.append(node)
    status.n = len(status.nodes)
    return status


def test_the_run_ends_with_one_line_saying_what_happened():
    ran = status_of("succeeded", "", [("situate", "succeeded", 14.0), ("situate/look", "succeeded", 1.0),
                                      ("swipe", "succeeded", 9.5)])
    assert run_summary(ran) == "light_switch: succeeded after 23.5 s, 3 nodes ran"
    failed = status_of("aborted", "swipe: right arm skipped waypoint 4 of 4",
                       [("situate", "succeeded", 14.0), ("swipe", "aborted", 9.5)])
    assert run_summary(failed) == ("light_switch: aborted after 23.5 s, 2 nodes ran, 1 aborted "
                                   "(swipe: right arm skipped waypoint 4 of 4)")
