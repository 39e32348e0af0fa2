"""Test helpers: processes that are always cleaned up, and condition waits with deadlines."""
from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


class Processes:
    """Starts child processes in their own process groups and ends them all at teardown."""

    def __init__(self) -> None:
        self.started: list[subprocess.Popen] = []

    def start(self, args: list[str], **kwargs) -> subprocess.Popen:
        env = dict(os.environ, PYTHONUNBUFFERED="1", **kwargs.pop("env", {}))
        proc = subprocess.Popen(args, env=env, start_new_session=True, cwd=kwargs.pop("cwd", REPO),
                                **kwargs)
        self.started.append(proc)
        return proc

    def python(self, *args: str, **kwargs) -> subprocess.Popen:
        return self.start([sys.executable, *args], **kwargs)

    def stop_all(self) -> None:
        for proc in reversed(self.started):
            _end_group(proc)


def _end_group(proc: subprocess.Popen) -> None:
    for sig, grace in ((signal.SIGINT, 5.0), (signal.SIGTERM, 2.0), (signal.SIGKILL, 2.0)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            break
        try:
            proc.wait(timeout=grace)
        except subprocess.TimeoutExpired:
            continue
        # The leader is gone; end anything else left in its group.
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        break


def free_udpm_url() -> str:
    """A udpm URL on a random port of this xdist worker's own range, so parallel runs never meet.

    A set uses the port and the few above it (rosco.channels.STREAM_PORTS): ports step by PORT_SPAN."""
    from rosco.channels import PORT_SPAN

    worker = os.environ.get("PYTEST_XDIST_WORKER", "gw0")
    index = int(worker[2:]) if worker[2:].isdigit() else 0
    return f"udpm://239.255.76.67:{20000 + index * 10000 + PORT_SPAN * random.randrange(10000 // PORT_SPAN - 1)}?ttl=0"


def wait_for(predicate, timeout: float, poll: float = 0.02) -> bool:
    """Test-side condition wait with a wall deadline."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(poll)
    return predicate()
