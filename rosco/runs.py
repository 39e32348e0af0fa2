"""The executive's run protocol as its clients speak it: commands out, statuses in.

`rosco run`, the learner's practice and the benchmarks ask the executive to run behaviors and
follow the runs; they speak to it only through these two channels, as they would to any
process, so the protocol lives in the backbone beside the channel table.
"""
from __future__ import annotations

import queue
import threading
import time
import uuid

from lcmtypes import executive_command_t, executive_status_t
from rosco.bus import Bus

COMMAND_CHANNEL, STATUS_CHANNEL = "executive/command", "executive/status"


class StatusFollower:
    """Every executive status in arrival order, and the newest one.

    Node changes go out one message per change, so a reader that only looked at the newest
    message would miss nodes that start and end between two looks (and print them out of order).
    """

    def __init__(self, bus: Bus) -> None:
        self.latest: executive_status_t | None = None
        self._queue: queue.Queue[executive_status_t] = queue.Queue()
        self._bus = bus
        self._subscription = bus.subscribe(STATUS_CHANNEL, executive_status_t, self._on_status)

    def close(self) -> None:
        """Stops listening (a long-lived process follows runs only while it needs to)."""
        self._bus.unsubscribe(self._subscription)

    def _on_status(self, msg: executive_status_t) -> None:
        self.latest = msg
        self._queue.put(msg)

    def next(self, timeout: float) -> executive_status_t | None:
        """The next status not yet returned, or None when none arrives within `timeout` s."""
        try:
            return self._queue.get(timeout=timeout)
        except queue.Empty:
            return None

    def wait(self, timeout: float) -> executive_status_t | None:
        """The newest status after at most `timeout` s (skipping the ones in between)."""
        status = self.next(timeout)
        while status is not None and not self._queue.empty():
            status = self._queue.get_nowait()
        return status or self.latest


def run_command(file: str, deployment: str = "", home: str = "default", learning_mode: str = "",
                node: str = "", step: bool = False) -> executive_command_t:
    """A `run` (or `run_node`) command with a fresh run id."""
    cmd = executive_command_t()
    cmd.command, cmd.file, cmd.node = ("run_node" if node else "run"), file, node
    cmd.step_mode, cmd.run_id = step, uuid.uuid4().hex[:8]
    cmd.deployment, cmd.home, cmd.learning_mode = deployment, home, learning_mode
    return cmd


def stop_command() -> executive_command_t:
    cmd = executive_command_t()
    cmd.command = "stop"
    return cmd


class RunLost(RuntimeError):
    """The executive fell silent, or forgot the run (it restarted)."""


def wait_for_run(follower: StatusFollower, run_id: str, cancelled: threading.Event, silent_s: float = 15.0,
                 poll_s: float = 0.2) -> executive_status_t | None:
    """The run's final status (state idle, last_outcome set); None if `cancelled` was set first.

    Raises RunLost when no status came for `silent_s` of wall time (the executive's heartbeat is
    2 Hz of wall time), or when statuses of another run came after ours had started."""
    heard_at, started = time.monotonic(), False
    while not cancelled.is_set():
        status = follower.next(poll_s)
        if status is None:
            if time.monotonic() - heard_at > silent_s:
                raise RunLost(f"the executive fell silent for {silent_s:g} s during run {run_id}")
            continue
        heard_at = time.monotonic()
        if status.run_id != run_id:
            if started:
                raise RunLost(f"the executive lost run {run_id} (it restarted?)")
            continue
        started = True
        if status.state == "idle" and status.last_outcome:
            return status
    return None
