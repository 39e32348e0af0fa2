"""`rosco log`: record with lcm-logger, read with `log show`, replay with lcm-logplayer, on the test's bus."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import lcm
import pytest

import lcmtypes
from tests.support import Processes, wait_for

JUNK = b"\x00\x01 garbage, not an LCM message"
PING_PAYLOAD = "hello from test_logs"


def rosco(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "rosco.cli", *args], capture_output=True, text=True, timeout=60)


def logged(path: Path) -> list[tuple[str, bytes]]:
    """(channel, data) of every complete event so far; the logger may be mid-write."""
    if not path.exists():
        return []
    return [(event.channel, event.data) for event in lcm.EventLog(str(path), "r")]


def sample_messages() -> dict[str, list[bytes]]:
    status = lcmtypes.process_status_t()
    status.launch_name = "test-launch"
    arm = lcmtypes.process_info_t()
    arm.name, arm.state, arm.pid = "arm", "running", 4242
    status.processes, status.n = [arm], 1

    ping = lcmtypes.ping_goal_t()
    ping.payload, ping.hold_s = PING_PAYLOAD, 0.25
    goal = lcmtypes.action_goal_t()
    goal.goal_id, goal.client_id = "goal-1", "test"
    goal.goal = ping.encode()
    goal.size = len(goal.goal)
    bad_goal = lcmtypes.action_goal_t()
    bad_goal.goal_id = "goal-garbage"
    bad_goal.goal = b"not a payload"
    bad_goal.size = len(bad_goal.goal)
    return {"process_status": [status.encode()],
            "actions/ping/goal": [goal.encode(), bad_goal.encode()],
            "junk": [JUNK]}


@dataclass
class RecordedLog:
    path: Path
    messages: dict[str, list[bytes]]


@pytest.fixture
def recorded_log(processes: Processes, tmp_path: Path, lcm_url: str) -> RecordedLog:
    """A log written by `rosco log record` while this test published on its bus, stopped by Ctrl-C."""
    path = tmp_path / "session.lcmlog"
    with (tmp_path / "recorder.out").open("w") as output:
        recorder = processes.python("-m", "rosco.cli", "log", "record", str(path), stdout=output, stderr=output)
    publisher = lcm.LCM(lcm_url)
    # The logger is ready once what we publish shows up in its file.
    assert wait_for(lambda: publisher.publish("junk", JUNK) or ("junk", JUNK) in logged(path), 20, poll=0.1), \
        (tmp_path / "recorder.out").read_text()
    messages = sample_messages()

    def publish_all() -> None:
        for channel, payloads in messages.items():
            for data in payloads:
                publisher.publish(channel, data)

    expected = {(channel, data) for channel, payloads in messages.items() for data in payloads}
    assert wait_for(lambda: publish_all() or expected <= set(logged(path)), 20, poll=0.3)
    os.killpg(recorder.pid, signal.SIGINT)  # as Ctrl-C in a terminal: the whole group gets it
    assert recorder.wait(timeout=10) == 0, (tmp_path / "recorder.out").read_text()
    return RecordedLog(path, messages)


def test_show_decodes_fields_payloads_and_reports_garbage(recorded_log: RecordedLog) -> None:
    done = rosco("log", "show", str(recorded_log.path))
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    status_line = next(line for line in lines if "  process_status  " in line)
    assert "lcmtypes.process_status_t" in status_line
    assert '"test-launch"' in status_line and "pid: 4242" in status_line
    goal_line = next(line for line in lines if '"goal-1"' in line)
    assert "lcmtypes.action_goal_t" in goal_line and "lcmtypes.ping_goal_t" in goal_line
    assert f'"{PING_PAYLOAD}"' in goal_line
    garbage_goal = next(line for line in lines if '"goal-garbage"' in line)
    assert "<undecodable, 13 bytes>" in garbage_goal
    junk_line = next(line for line in lines if "  junk  " in line)
    assert junk_line.endswith(f"<undecodable, {len(JUNK)} bytes>")
    assert lines[0].startswith("+0.000000s  ")


def test_show_json_parses_and_filters(recorded_log: RecordedLog) -> None:
    done = rosco("log", "show", str(recorded_log.path), "--json")
    assert done.returncode == 0, done.stderr
    events = [json.loads(line) for line in done.stdout.splitlines()]
    by_channel: dict[str, list[dict]] = {}
    for event in events:
        by_channel.setdefault(event["channel"], []).append(event)
    assert events[0]["t"] == 0.0 and all(b["t"] >= a["t"] for a, b in zip(events, events[1:]))

    status = by_channel["process_status"][0]
    assert status["type"] == "lcmtypes.process_status_t"
    assert status["fields"]["launch_name"] == "test-launch"
    arm = status["fields"]["processes"][0]
    assert (arm["name"], arm["state"], arm["pid"]) == ("arm", "running", 4242)

    goals = {e["fields"]["goal_id"]: e["fields"] for e in by_channel["actions/ping/goal"]}
    assert goals["goal-1"]["goal"] == {"type": "lcmtypes.ping_goal_t",
                                      "fields": {"payload": PING_PAYLOAD, "hold_s": 0.25}}
    assert goals["goal-garbage"]["goal"] == "<undecodable, 13 bytes>"

    junk = by_channel["junk"][0]
    assert junk["type"] is None and junk["fields"] is None and junk["size"] == len(JUNK)

    filtered = rosco("log", "show", str(recorded_log.path), "--json", "--channel", "actions/.*", "--limit", "1")
    assert filtered.returncode == 0, filtered.stderr
    assert [json.loads(line)["channel"] for line in filtered.stdout.splitlines()] == ["actions/ping/goal"]


def test_summary_counts_channels_and_types(recorded_log: RecordedLog) -> None:
    done = rosco("log", "show", str(recorded_log.path), "--summary", "--json")
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    channels = {c["channel"]: c for c in summary["channels"]}
    assert set(channels) == {"process_status", "actions/ping/goal", "junk"}
    assert channels["process_status"]["types"] == ["lcmtypes.process_status_t"]
    assert channels["actions/ping/goal"]["types"] == ["lcmtypes.action_goal_t"]
    assert channels["junk"]["types"] == ["<undecodable>"]
    assert summary["events"] == sum(c["count"] for c in channels.values()) == len(logged(recorded_log.path))

    text = rosco("log", "show", str(recorded_log.path), "--summary")
    assert text.returncode == 0, text.stderr
    assert "lcmtypes.process_status_t" in text.stdout and "CHANNEL" in text.stdout


class Listener:
    """Everything heard on the test's bus, on a thread, so playback can be checked as it arrives."""

    def __init__(self, url: str) -> None:
        self.heard: list[tuple[str, bytes]] = []
        self._lc = lcm.LCM(url)
        self._lc.subscribe(".*", lambda channel, data: self.heard.append((channel, data)))
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)

    def _spin(self) -> None:
        while not self._stop.is_set():
            self._lc.handle_timeout(50)

    def __enter__(self) -> "Listener":
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=5)


@pytest.fixture
def listener(lcm_url: str) -> Iterator[Listener]:
    with Listener(lcm_url) as heard:
        yield heard


def test_play_republishes_the_log(recorded_log: RecordedLog, listener: Listener) -> None:
    done = rosco("log", "play", str(recorded_log.path), "--speed", "10")
    assert done.returncode == 0, done.stderr
    expected = {(channel, data) for channel, payloads in recorded_log.messages.items() for data in payloads}
    assert wait_for(lambda: expected <= set(listener.heard), 10), listener.heard

    listener.heard.clear()
    done = rosco("log", "play", str(recorded_log.path), "--speed", "10", "--channels", "process_status|junk")
    assert done.returncode == 0, done.stderr
    assert wait_for(lambda: {"process_status", "junk"} <= {c for c, _ in listener.heard}, 10), listener.heard
    assert "actions/ping/goal" not in {c for c, _ in listener.heard}


@pytest.mark.parametrize("command", ["show", "play"])
@pytest.mark.parametrize("kind", ["missing", "not-a-log", "directory"])
def test_bad_log_file_is_a_one_line_error(command: str, kind: str, tmp_path: Path) -> None:
    path = tmp_path / "input.lcmlog"
    if kind == "not-a-log":
        path.write_text("name: open_drawer\nstates: []\n")
    elif kind == "directory":
        path.mkdir()
    done = rosco("log", command, str(path))
    assert done.returncode == 2
    assert len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert str(path) in done.stderr and "Traceback" not in done.stderr


def test_record_refuses_to_overwrite_without_force(tmp_path: Path) -> None:
    path = tmp_path / "precious.lcmlog"
    path.write_bytes(b"keep me")
    done = rosco("log", "record", str(path))
    assert done.returncode == 2
    assert "--force" in done.stderr and str(path) in done.stderr
    assert path.read_bytes() == b"keep me"


def test_a_stop_signal_to_the_recorder_alone_is_passed_on_and_the_log_is_kept(processes, tmp_path, lcm_url):
    path = tmp_path / "alone.lcmlog"
    with (tmp_path / "recorder.out").open("w") as output:
        recorder = processes.python("-m", "rosco.cli", "log", "record", str(path), stdout=output, stderr=output)
    publisher = lcm.LCM(lcm_url)
    assert wait_for(lambda: publisher.publish("junk", JUNK) or ("junk", JUNK) in logged(path), 20, poll=0.1)
    recorder.send_signal(signal.SIGTERM)      # to `rosco log record` only, not to lcm-logger
    assert recorder.wait(timeout=10) == 0, (tmp_path / "recorder.out").read_text()
    assert ("junk", JUNK) in logged(path)


def test_a_log_holds_the_streams_of_every_port_and_play_sends_each_on_its_own(processes, tmp_path, lcm_url):
    """Regression: joint_states and the other sensor streams travel on ports of their own
    (rosco.channels.STREAM_PORTS); a logger of the bus URL alone missed them."""
    from rosco.bus import Bus
    from rosco.logs import _part_path

    path = tmp_path / "streams.lcmlog"
    with (tmp_path / "recorder.out").open("w") as output:
        recorder = processes.python("-m", "rosco.cli", "log", "record", str(path), stdout=output, stderr=output)
    states = lcmtypes.joint_state_t()
    states.n, states.name, states.position, states.velocity, states.effort = 1, ["torso_lift_joint"], [0.1], [0.0], [0.0]
    with Bus("test_logs", lcm_url) as bus:
        def publish_both() -> None:
            bus.publish_raw("junk", JUNK)
            bus.publish("joint_states", states)

        assert wait_for(lambda: publish_both() or (("junk", JUNK) in logged(path) and
                                                   ("joint_states", states.encode()) in logged(_part_path(path, 1))),
                        20, poll=0.2), (tmp_path / "recorder.out").read_text()
        os.killpg(recorder.pid, signal.SIGINT)
        assert recorder.wait(timeout=10) == 0, (tmp_path / "recorder.out").read_text()
        events = list(lcm.EventLog(str(path), "r"))
        assert {"junk", "joint_states"} <= {e.channel for e in events}
        assert [e.timestamp for e in events] == sorted(e.timestamp for e in events), [(e.channel, e.timestamp) for e in events][:6]
        assert not list(tmp_path.glob(".*port*")), "the ports' part logs are merged and removed"

        heard_on_stream_port: list[bytes] = []
        bus.subscribe_raw("joint_states", lambda _channel, data: heard_on_stream_port.append(data))
        with Listener(lcm_url) as base_port:
            done = rosco("log", "play", str(path), "--speed", "10")
            assert done.returncode == 0, done.stderr
            assert wait_for(lambda: heard_on_stream_port and ("junk", JUNK) in base_port.heard, 10)
            assert "joint_states" not in {c for c, _ in base_port.heard}
