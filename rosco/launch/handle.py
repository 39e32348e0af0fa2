"""Start a launch set as a `rosco launch` subprocess, wait until it runs, and stop it.

For the demo and for tests: the launcher runs in its own process group, exactly as a user
would start it, and is followed over `process_status`, so "running" means what `rosco ps`
would show. Leaving `launched()` always stops the set (SIGINT, then harder), even on errors.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Iterator, TextIO

from lcmtypes import process_info_t, process_status_t

from rosco.errors import UserError
from rosco.launch.config import LaunchSet, load_launch_set
from rosco.launch.runner import KILL_GRACE_S, RUNNING, TERM_GRACE_S, set_lcm_url
from rosco.launch.status import StatusListener

LAUNCH_TIMEOUT_S = 20.0
OUTPUT_TAIL_LINES = 20


class LaunchError(UserError):
    """The set did not come up (or the launcher died); the message carries its last output."""

    exit_code = 1


class LaunchHandle:
    """A running `rosco launch`: its status, its output, and a clean way to stop it."""

    def __init__(self, launch_set: LaunchSet, lcm_url: str, log_dir: Path | None = None,
                 echo: TextIO | None = None, env: dict[str, str] | None = None) -> None:
        self.launch_set = launch_set
        self.lcm_url = lcm_url
        self._echo = echo
        self._lines: list[str] = []
        self._lines_lock = threading.Lock()
        self._listener = StatusListener(lcm_url)  # before the launcher's first status
        argv = [sys.executable, "-m", "rosco.launch", "launch", str(launch_set.source.resolve()),
                "--lcm-url", lcm_url]
        if log_dir is not None:
            argv += ["--log-dir", str(log_dir)]
        self.proc = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, encoding="utf-8", errors="replace",
                                     start_new_session=True,
                                     env={**os.environ, **(env or {}), "PYTHONUNBUFFERED": "1"})
        self._reader = threading.Thread(target=self._read_output, name="launch-output", daemon=True)
        self._reader.start()

    @property
    def pid(self) -> int:
        return self.proc.pid

    @property
    def status(self) -> process_status_t | None:
        """The launcher's newest process_status, None before the first one."""
        return self._listener.of(self.proc.pid)

    def process(self, name: str) -> process_info_t | None:
        status = self.status
        return next((p for p in status.processes if p.name == name), None) if status else None

    @property
    def log_dir(self) -> Path | None:
        status = self.status
        return Path(status.log_dir) if status and status.log_dir else None

    def output(self) -> str:
        """Everything the launcher printed so far (its lines and its children's `[name]` lines)."""
        with self._lines_lock:
            return "".join(self._lines)

    def wait_until(self, predicate: Callable[[process_status_t], bool], timeout: float) -> bool:
        """True once a status satisfies predicate; False at the deadline or if the launcher exits."""
        def done() -> bool:
            status = self.status
            return (status is not None and predicate(status)) or self.proc.poll() is not None

        self._listener.wait_for(done, timeout)
        status = self.status
        return status is not None and predicate(status)

    def wait_running(self, timeout: float = LAUNCH_TIMEOUT_S) -> process_status_t:
        """Blocks until every process of the set is running; LaunchError otherwise."""
        if self.wait_until(all_running, timeout):
            assert self.status is not None
            return self.status
        code = self.proc.poll()
        if code is not None:
            why = f"the launcher exited with code {code}"
        else:
            states = ", ".join(f"{p.name}={p.state}" for p in self.status.processes) \
                if self.status else "no process_status heard"
            why = f"not every process was running after {timeout:g} s ({states})"
        raise LaunchError(f"launch set '{self.launch_set.name}' did not come up: {why}; last output:\n"
                          + self.tail())

    def tail(self, lines: int = OUTPUT_TAIL_LINES) -> str:
        with self._lines_lock:
            return "".join(self._lines[-lines:])

    def wait(self, timeout: float) -> int | None:
        """The launcher's exit code once it exits by itself, None if still running at the deadline."""
        try:
            code = self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            return None
        self._reader.join(timeout=2.0)
        return code

    def stop(self, timeout: float | None = None) -> int:
        """SIGINT to the launcher (it stops the set); SIGKILL its group if it does not finish.

        A killed launcher still takes its children along (their PDEATHSIG is SIGTERM).
        """
        if timeout is None:
            timeout = self.launch_set.shutdown_timeout + TERM_GRACE_S + KILL_GRACE_S + 2.0
        try:
            if self.proc.poll() is None:
                _signal_group(self.proc.pid, signal.SIGINT)
                if self.wait(timeout) is None:
                    _signal_group(self.proc.pid, signal.SIGKILL)
            return self.proc.wait()
        finally:
            self._listener.close()

    def _read_output(self) -> None:
        assert self.proc.stdout is not None
        with self.proc.stdout:
            for line in self.proc.stdout:
                with self._lines_lock:
                    self._lines.append(line)
                if self._echo is not None:
                    self._echo.write(line)
                    self._echo.flush()


def _signal_group(pgid: int, sig: signal.Signals) -> None:
    try:
        os.killpg(pgid, sig)
    except ProcessLookupError:  # it exited by itself meanwhile
        pass


def all_running(status: process_status_t) -> bool:
    return status.n > 0 and all(p.state == RUNNING for p in status.processes)


def start_launch(set_or_file: str | Path, *, lcm_url: str | None = None,
                 log_dir: Path | None = None, echo: TextIO | None = None,
                 env: dict[str, str] | None = None) -> LaunchHandle:
    """Starts `rosco launch set_or_file` in the background; the caller must stop() it.

    The file is validated here first (a bad file raises LaunchFileError and starts nothing).
    The URL is resolved like the launcher does (lcm_url, else $LCM_DEFAULT_URL, else the
    file's) and passed to it explicitly.
    """
    launch_set = load_launch_set(set_or_file)
    return LaunchHandle(launch_set, set_lcm_url(lcm_url, launch_set.lcm_url), log_dir, echo, env)


@contextmanager
def launched(set_or_file: str | Path, *, lcm_url: str | None = None, log_dir: Path | None = None,
             timeout: float = LAUNCH_TIMEOUT_S, wait_running: bool = True,
             echo: TextIO | None = None,
             env: dict[str, str] | None = None) -> Iterator[LaunchHandle]:
    """A launch set for the duration of a with-block, stopped on leaving it (even on errors).

    With wait_running, the block starts only when every process reports `running`
    (LaunchError, carrying the launcher's last output, after `timeout` s).
    """
    handle = start_launch(set_or_file, lcm_url=lcm_url, log_dir=log_dir, echo=echo, env=env)
    try:
        if wait_running:
            handle.wait_running(timeout)
        yield handle
    finally:
        handle.stop()
