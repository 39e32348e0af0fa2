"""Actions over real udpm between real processes: every actionlib outcome, cancel, LOST, respawn."""
from __future__ import annotations

import signal
import subprocess
import threading
import time
from typing import Iterator

import pytest
from lcmtypes import action_goal_t, goal_id_t, goal_status_array_t, ping_goal_t

from rosco.actions import ActionClient, ActionServerUnavailable, CommState, GoalStatus
from rosco.bus import Bus
from rosco.channels import PING
from rosco.clock import Clock
from tests.support import Processes, wait_for


@pytest.fixture
def bus() -> Iterator[Bus]:
    with Bus("test-client") as b:
        yield b


@pytest.fixture
def client(bus: Bus) -> Iterator[ActionClient]:
    c = ActionClient(bus, Clock(bus), PING)
    yield c
    c.close()


def start_server(processes: Processes, policy: str = "parallel") -> subprocess.Popen:
    proc = processes.python("-m", "tests.servers.ping_server", policy,
                            stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "READY"
    return proc


def goal(payload: str = "hi", hold_s: float = 0.0) -> ping_goal_t:
    g = ping_goal_t()
    g.payload, g.hold_s = payload, hold_s
    return g


def test_goal_succeeds_with_typed_result(processes, client):
    server = start_server(processes)
    handle = client.call(goal("hello"), timeout=5)
    assert handle.comm_state is CommState.DONE
    assert handle.status is GoalStatus.SUCCEEDED
    assert handle.result.payload == "hello"
    assert handle.result.pid == server.pid


def test_goal_aborted_carries_the_reason(processes, client):
    start_server(processes)
    handle = client.call(goal("abort"), timeout=5)
    assert handle.status is GoalStatus.ABORTED
    assert "payload asks to abort" in handle.text


def test_goal_rejected_carries_the_reason(processes, client):
    start_server(processes)
    handle = client.call(goal("reject"), timeout=5)
    assert handle.status is GoalStatus.REJECTED
    assert "rejected" in handle.text


def test_cancel_while_active_preempts_after_feedback(processes, client):
    start_server(processes)
    feedback = []
    handle = client.send_goal(goal("long", hold_s=30), feedback_cb=feedback.append)
    assert wait_for(lambda: handle.comm_state is CommState.ACTIVE and feedback, 5)
    handle.cancel()
    assert handle.wait(5)
    assert handle.status is GoalStatus.PREEMPTED
    assert feedback[-1].elapsed_s > 0


def test_cancel_before_accept_recalls_a_pending_goal(processes, client):
    start_server(processes, policy="queue")
    first = client.send_goal(goal("busy", hold_s=30))
    second = client.send_goal(goal("waiting"))
    assert wait_for(lambda: second.comm_state is CommState.PENDING, 5)
    second.cancel()
    assert second.wait(5)
    assert second.status is GoalStatus.RECALLED
    assert first.comm_state is CommState.ACTIVE
    first.cancel()
    assert first.wait(5) and first.status is GoalStatus.PREEMPTED


def test_a_cancel_that_arrives_before_its_goal_recalls_the_goal(processes, bus, client):
    start_server(processes)
    assert client.wait_for_server(5)
    statuses: dict[str, int] = {}
    bus.subscribe(PING.channel("status"), goal_status_array_t,
                  lambda m: statuses.update({s.goal_id.id: s.status for s in m.status_list}))
    cancel = goal_id_t()
    cancel.id = "early-cancelled-goal"
    bus.publish(PING.channel("cancel"), cancel)
    envelope = action_goal_t()
    envelope.goal_id = "early-cancelled-goal"
    envelope.goal = goal("late", hold_s=30).encode()
    envelope.size = len(envelope.goal)
    # The cancel must be processed first; a short settle on the server's status stream.
    assert wait_for(lambda: client.live_server() is not None, 2)
    bus.publish(PING.channel("goal"), envelope)
    assert wait_for(lambda: statuses.get("early-cancelled-goal") == GoalStatus.RECALLED, 5)


def test_cancel_all_preempts_every_goal(processes, client):
    start_server(processes)
    handles = [client.send_goal(goal(f"g{i}", hold_s=30)) for i in range(3)]
    assert wait_for(lambda: all(h.comm_state is CommState.ACTIVE for h in handles), 5)
    client.cancel_all()
    assert all(h.wait(5) for h in handles)
    assert [h.status for h in handles] == [GoalStatus.PREEMPTED] * 3


def test_cancel_by_stamp_spares_later_goals(processes, client):
    start_server(processes)
    early = client.send_goal(goal("early", hold_s=30))
    time.sleep(0.01)  # distinct wall-clock stamps for the two goals
    late = client.send_goal(goal("late", hold_s=1.0))
    assert late.stamp > early.stamp
    assert wait_for(lambda: late.comm_state is CommState.ACTIVE, 5)
    client.cancel_goals_at_and_before(early.stamp)
    assert early.wait(5) and early.status is GoalStatus.PREEMPTED
    assert late.wait(5) and late.status is GoalStatus.SUCCEEDED


def test_killed_server_makes_the_goal_lost_within_one_second(processes, client):
    server = start_server(processes)
    handle = client.send_goal(goal("doomed", hold_s=60))
    assert wait_for(lambda: handle.comm_state is CommState.ACTIVE, 5)
    killed_at = time.monotonic()
    server.send_signal(signal.SIGKILL)
    assert handle.wait(3)
    lost_after = time.monotonic() - killed_at
    assert handle.status is GoalStatus.LOST and handle.comm_state is CommState.LOST
    assert lost_after <= 1.0, f"LOST only after {lost_after:.2f} s"
    assert "silent" in handle.text


def test_respawned_server_serves_the_next_goal_and_never_runs_the_old_one(processes, client):
    first = start_server(processes)
    old = client.send_goal(goal("old", hold_s=60))
    assert wait_for(lambda: old.comm_state is CommState.ACTIVE, 5)
    first.send_signal(signal.SIGKILL)
    first.wait(5)
    second = start_server(processes)
    assert old.wait(3) and old.status is GoalStatus.LOST
    new = client.call(goal("new"), timeout=5)
    assert new.status is GoalStatus.SUCCEEDED and new.result.pid == second.pid
    second.send_signal(signal.SIGINT)
    out, _ = second.communicate(timeout=10)
    ran = [line.split()[1] for line in out.splitlines() if line.startswith("RUN ")]
    assert ran == [new.id], f"the respawned server ran {ran}"


def test_two_clients_share_one_server(processes):
    start_server(processes)
    results: dict[str, list] = {}

    def use_client(name: str) -> None:
        with Bus(name) as own_bus:
            own = ActionClient(own_bus, Clock(own_bus), PING)
            handles = [own.send_goal(goal(f"{name}-{i}", hold_s=0.05)) for i in range(10)]
            results[name] = [(h.wait(10), h.status, h.result.payload if h.result else None)
                             for h in handles]
            own.close()

    threads = [threading.Thread(target=use_client, args=(n,)) for n in ("alice", "bob")]
    for t in threads:
        t.start()
    for t in threads:
        t.join(30)
    for name in ("alice", "bob"):
        assert results[name] == [(True, GoalStatus.SUCCEEDED, f"{name}-{i}") for i in range(10)]


def test_no_server_is_a_clear_error_not_a_hang(client):
    started = time.monotonic()
    with pytest.raises(ActionServerUnavailable, match="no server for action 'ping'"):
        client.send_goal(goal(), server_timeout=0.5)
    assert time.monotonic() - started < 2.0


def test_a_goal_sent_before_the_server_starts_waits_for_it(processes, client):
    outcome: list = []
    sender = threading.Thread(target=lambda: outcome.append(
        client.call(goal("early bird"), timeout=10, server_timeout=15)))
    sender.start()
    start_server(processes)
    sender.join(20)
    assert outcome and outcome[0].status is GoalStatus.SUCCEEDED
    assert outcome[0].result.payload == "early bird"


def test_ending_a_goal_twice_is_refused_and_the_first_ending_stands(client, bus):
    from rosco.actions import ActionServer
    from rosco.actions.server import InvalidTransition

    errors: list[Exception] = []

    def execute(handle):
        handle.succeed()
        try:
            handle.abort(text="too late")
        except InvalidTransition as exc:
            errors.append(exc)

    server = ActionServer(bus, Clock(bus), PING, execute).start()
    try:
        handle = client.call(goal(), timeout=5)
    finally:
        server.close()
    assert handle.status is GoalStatus.SUCCEEDED
    assert errors and "cannot abort a goal that is SUCCEEDED" in str(errors[0])


def test_an_inline_server_answers_on_its_handler_thread_with_the_same_semantics(client, bus):
    from lcmtypes import ping_result_t

    from rosco.actions import ActionServer

    threads: list[str] = []

    def execute(handle):
        threads.append(threading.current_thread().name)
        if handle.goal.payload == "fail":
            raise ValueError("asked to fail")
        result = ping_result_t()
        result.payload = handle.goal.payload.upper()
        return result

    server = ActionServer(bus, Clock(bus), PING, execute, inline=True,
                          validate=lambda g: "no empty payloads" if not g.payload else None).start()
    try:
        done = client.call(goal("quick"), timeout=5)
        failed = client.call(goal("fail"), timeout=5)
        rejected = client.call(goal(""), timeout=5)
    finally:
        server.close()
    assert done.status is GoalStatus.SUCCEEDED and done.result.payload == "QUICK"
    assert failed.status is GoalStatus.ABORTED and "asked to fail" in failed.text
    assert rejected.status is GoalStatus.REJECTED and rejected.text == "no empty payloads"
    assert threads == [f"lcm-{bus.name}"] * 2


def test_status_values_map_to_their_enum_members_and_unknown_ones_are_refused():
    assert [GoalStatus.of(int(status)) for status in GoalStatus] == list(GoalStatus)
    for bad in (-1, 10, 127):
        with pytest.raises(ValueError):
            GoalStatus.of(bad)
