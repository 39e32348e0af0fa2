"""Listening to launchers: the latest `process_status` of every launcher on the bus."""
from __future__ import annotations

import socket
import threading
import time
from typing import Callable

from lcmtypes import process_status_t

from rosco.bus import Bus
from rosco.launch.runner import STATUS_CHANNEL

LauncherKey = tuple[str, int]  # (host, launcher pid): pids repeat across hosts


class StatusListener:
    """Keeps the newest status per launcher and lets callers wait for a condition on them."""

    def __init__(self, lcm_url: str | None = None) -> None:
        self._latest: dict[LauncherKey, process_status_t] = {}
        self._changed = threading.Condition()
        self._bus = Bus("launch-status", lcm_url)
        self._bus.subscribe(STATUS_CHANNEL, process_status_t, self._on_status)
        self._bus.start()

    def _on_status(self, msg: process_status_t) -> None:
        with self._changed:
            self._latest[(msg.host, msg.launcher_pid)] = msg
            self._changed.notify_all()

    def launchers(self) -> list[process_status_t]:
        with self._changed:
            return sorted(self._latest.values(), key=lambda m: (m.host, m.launcher_pid))

    def of(self, launcher_pid: int, host: str | None = None) -> process_status_t | None:
        """The newest status of one launcher (by default one on this host)."""
        with self._changed:
            return self._latest.get((host or socket.gethostname(), launcher_pid))

    def wait_for(self, predicate: Callable[[], bool], timeout: float) -> bool:
        """True as soon as predicate() holds after some status arrived; False at the deadline."""
        deadline = time.monotonic() + timeout
        with self._changed:
            while not predicate():
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return False
                # Short waits so conditions on other things (a process exiting) are seen too.
                self._changed.wait(min(remaining, 0.1))
            return True

    def close(self) -> None:
        self._bus.close()
