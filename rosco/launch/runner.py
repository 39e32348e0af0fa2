"""The supervisor: starts a process set, restarts what may restart, and stops it all cleanly.

Each child runs in its own process group (so a signal reaches its own children too) with
PR_SET_PDEATHSIG, so a launcher that dies hard takes its children with it. PDEATHSIG fires
when the *thread* that forked exits, so every spawn happens on the thread that calls `run()`
(the main thread under `rosco launch`). Supervision uses wall time: a dead process is dead
however fast a simulator runs.
"""
from __future__ import annotations

import ctypes
import functools
import os
import shlex
import signal
import socket
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import BinaryIO, TextIO

from lcmtypes import process_info_t, process_status_t

from rosco.bus import DEFAULT_LCM_URL, Bus
from rosco.errors import UserError
from rosco.launch.config import LaunchSet, ProcessSpec
from rosco.paths import rosco_home

STATUS_CHANNEL = "process_status"
STATUS_PERIOD_S = 1.0
TICK_S = 0.05
# A child alive this long counts as running: one that crashes at start never looks healthy.
RUNNING_AFTER_S = 0.5
TERM_GRACE_S = 2.0
KILL_GRACE_S = 2.0
SPAWN_FAILED_EXIT_CODE = 127  # what a shell reports for a command it cannot run
PR_SET_PDEATHSIG = 1
_LIBC = ctypes.CDLL(None, use_errno=True)

STARTING, RUNNING, RESPAWNING, EXITED, STOPPED = "starting", "running", "respawning", "exited", "stopped"


def set_lcm_url(flag: str | None, file_url: str | None) -> str:
    """One URL for the whole set: --lcm-url, else $LCM_DEFAULT_URL, else the file's, else LCM's."""
    return flag or os.environ.get("LCM_DEFAULT_URL") or file_url or DEFAULT_LCM_URL


def new_log_dir(set_name: str) -> Path:
    """$ROSCO_HOME/logs/<set>-<YYYYmmdd-HHMMSS>, with a suffix if that second is taken."""
    base = rosco_home() / "logs" / f"{set_name}-{datetime.now():%Y%m%d-%H%M%S}"
    base.parent.mkdir(parents=True, exist_ok=True)
    candidate, suffix = base, 1
    while True:
        try:
            candidate.mkdir()
            return candidate
        except FileExistsError:
            suffix += 1
            candidate = base.with_name(f"{base.name}-{suffix}")


def describe_exit(code: int) -> str:
    if code < 0:
        try:
            return f"was killed by {signal.Signals(-code).name} ({code})"
        except ValueError:
            return f"was killed by signal {-code} ({code})"
    return f"exited with code {code}"


def _die_with_launcher(launcher_pid: int) -> None:
    """Runs in the child between fork and exec: SIGTERM it when the launcher dies."""
    _LIBC.prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
    if os.getppid() != launcher_pid:  # the launcher died before prctl took effect
        os.kill(os.getpid(), signal.SIGTERM)


@dataclass
class Child:
    """One process of the set across its restarts."""

    spec: ProcessSpec
    log: BinaryIO
    command: str
    proc: subprocess.Popen | None = None
    state: str = STARTING
    exit_code: int = 0
    restarts: int = 0
    started_at: float = 0.0
    respawn_at: float = 0.0
    pumps: list[threading.Thread] = field(default_factory=list)

    def info(self, now: float) -> process_info_t:
        info = process_info_t()
        info.name, info.command, info.state = self.spec.name, self.command, self.state
        info.pid = self.proc.pid if self.proc else 0
        info.exit_code, info.restarts = self.exit_code, self.restarts
        info.uptime_s = now - self.started_at if self.proc else 0.0
        info.required, info.respawn = self.spec.required, self.spec.respawn
        return info


class Launcher:
    """Runs one launch set until a signal, a required process exiting, or nothing left to run."""

    def __init__(self, launch_set: LaunchSet, lcm_url: str | None = None,
                 log_dir: Path | None = None, out: TextIO | None = None) -> None:
        self.launch_set = launch_set
        self.lcm_url = set_lcm_url(lcm_url, launch_set.lcm_url)
        try:
            self._bus = Bus("launcher", self.lcm_url)
        except RuntimeError as err:
            raise UserError(f"cannot open LCM URL '{self.lcm_url}' ({err}); check --lcm-url, "
                            f"$LCM_DEFAULT_URL or the file's lcm_url") from err
        self._out = out or sys.stdout
        self._explicit_log_dir = log_dir
        self.log_dir: Path | None = None
        self._children: list[Child] = []
        self._groups: list[int] = []  # every process group started, in start order
        self._stop = threading.Event()
        self._out_lock = threading.Lock()
        self._host = socket.gethostname()
        self._seq = 0
        self._last_publish = 0.0

    def request_stop(self) -> None:
        """Asks run() to shut the set down (safe from any thread or a signal handler)."""
        self._stop.set()

    def run(self) -> int:
        """Starts the set and supervises it; 0 after a requested stop, 1 when it failed."""
        self.log_dir = self._explicit_log_dir or new_log_dir(self.launch_set.name)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        previous = self._install_signal_handlers()
        try:
            self.say(f"launch set '{self.launch_set.name}' from {self.launch_set.source}: "
                     f"{len(self.launch_set.processes)} processes on {self.lcm_url}")
            self.say(f"logs in {self.log_dir}")
            for spec in self.launch_set.processes:
                if self._stop.is_set():
                    break
                log = open(self.log_dir / f"{spec.name}.log", "ab")
                child = Child(spec, log, shlex.join(spec.argv()))
                self._children.append(child)
                self._spawn(child, time.monotonic())
            code = self._supervise()
        finally:
            self._shutdown()
            self._publish()
            for child in self._children:
                for pump in child.pumps:
                    pump.join(timeout=1.0)
                if not any(pump.is_alive() for pump in child.pumps):  # else it still writes
                    child.log.close()
            self._bus.close()
            for sig, handler in previous.items():
                signal.signal(sig, handler)
        return code

    def say(self, line: str) -> None:
        """The launcher's own lines, told apart from the children's `[name]` lines."""
        self._write(f"launch: {line}\n")

    def _write(self, text: str) -> None:
        with self._out_lock:
            try:
                self._out.write(text)
                self._out.flush()
            except (OSError, ValueError):  # a closed terminal or pipe must not stop supervision
                pass

    def _install_signal_handlers(self) -> dict[int, object]:
        if threading.current_thread() is not threading.main_thread():
            return {}
        previous = {}
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
            previous[sig] = signal.signal(sig, lambda *_: self.request_stop())
        return previous

    def _spawn(self, child: Child, now: float) -> None:
        spec = child.spec
        env = {**os.environ, **spec.env, "LCM_DEFAULT_URL": self.lcm_url, "PYTHONUNBUFFERED": "1"}
        child.started_at, child.state = now, STARTING
        try:
            proc = subprocess.Popen(spec.argv(), stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                    stderr=subprocess.STDOUT, env=env, cwd=spec.cwd,
                                    start_new_session=True,
                                    preexec_fn=functools.partial(_die_with_launcher, os.getpid()))
        except OSError as err:
            self.say(f"cannot start '{spec.name}': {err}")
            self._on_exit(child, SPAWN_FAILED_EXIT_CODE, now)
            return
        child.proc = proc
        self._groups.append(proc.pid)
        self.say(f"started '{spec.name}' (pid {proc.pid}): {child.command}")
        pump = threading.Thread(target=self._pump, args=(child, proc), name=f"out-{spec.name}",
                                daemon=True)
        pump.start()
        child.pumps = [p for p in child.pumps if p.is_alive()] + [pump]

    def _pump(self, child: Child, proc: subprocess.Popen) -> None:
        """Copies a child's output raw to its log and prefixed to the launcher's stdout."""
        prefix = f"[{child.spec.name}] "
        assert proc.stdout is not None
        with proc.stdout:
            for raw in iter(proc.stdout.readline, b""):
                with self._out_lock:
                    child.log.write(raw)
                    child.log.flush()
                text = raw.decode("utf-8", errors="replace")
                self._write(prefix + (text if text.endswith("\n") else text + "\n"))

    def _supervise(self) -> int:
        while not self._stop.is_set():
            now = time.monotonic()
            changed = False
            for child in self._children:
                changed |= self._step(child, now)
                if child.spec.required and child.state == EXITED:
                    self.say(f"required process '{child.spec.name}' {describe_exit(child.exit_code)}; "
                             f"stopping launch set '{self.launch_set.name}'")
                    return 1
            if all(child.state == EXITED for child in self._children):
                failed = [c.spec.name for c in self._children if c.exit_code != 0]
                self.say("every process has exited; nothing left to supervise"
                         + (f" (failed: {', '.join(failed)})" if failed else ""))
                return 1 if failed else 0
            if changed or now - self._last_publish >= STATUS_PERIOD_S:
                self._prune_groups()
                self._publish()
            self._stop.wait(TICK_S)
        return 0

    def _step(self, child: Child, now: float) -> bool:
        """Advances one child's state machine; True when its state changed."""
        if child.proc is not None and child.proc.poll() is not None:
            code = child.proc.returncode
            child.proc = None
            self._on_exit(child, code, now)
            return True
        if child.state == STARTING and child.proc and now - child.started_at >= RUNNING_AFTER_S:
            child.state = RUNNING
            return True
        if child.state == RESPAWNING and now >= child.respawn_at:
            child.restarts += 1
            self._spawn(child, now)
            return True
        return False

    def _on_exit(self, child: Child, code: int, now: float) -> None:
        spec = child.spec
        child.exit_code = code
        limit = spec.max_respawns
        if spec.respawn and (limit < 0 or child.restarts < limit):
            child.state, child.respawn_at = RESPAWNING, now + spec.respawn_delay
            of = "unlimited" if limit < 0 else f"of {limit}"
            self.say(f"'{spec.name}' {describe_exit(code)}; restarting in {spec.respawn_delay:g} s "
                     f"(restart {child.restarts + 1} {of})")
            return
        child.state = EXITED
        reason = f"; not restarting: it reached max_respawns={limit}" if spec.respawn else ""
        self.say(f"'{spec.name}' {describe_exit(code)}{reason}")

    def _shutdown(self) -> None:
        """SIGINT, then SIGTERM, then SIGKILL to every live process group, newest first."""
        for child in self._children:
            if child.state == RESPAWNING:
                child.state = STOPPED
        stages = ((signal.SIGINT, self.launch_set.shutdown_timeout),
                  (signal.SIGTERM, TERM_GRACE_S), (signal.SIGKILL, KILL_GRACE_S))
        for sig, grace in stages:
            groups = self._live_groups()
            if not groups:
                break
            if sig != signal.SIGINT:
                names = ", ".join(c.spec.name for c in self._children if c.proc) or "grandchildren"
                self.say(f"still running ({names}); sending {sig.name}")
            for pgid in groups:
                try:
                    os.killpg(pgid, sig)
                except ProcessLookupError:
                    pass
            deadline = time.monotonic() + grace
            while self._live_groups() and time.monotonic() < deadline:
                time.sleep(TICK_S)
        if self._live_groups():
            self.say("some processes survived SIGKILL (stuck in the kernel?)")

    def _live_groups(self) -> list[int]:
        """Groups that still have a member, newest first; reaps the children that stopped."""
        for child in self._children:
            if child.proc is not None and child.proc.poll() is not None:
                child.exit_code, child.proc, child.state = child.proc.returncode, None, STOPPED
                self._publish()
        return self._prune_groups()[::-1]

    def _prune_groups(self) -> list[int]:
        """Forgets empty groups promptly, so a reused pid is never signalled by mistake."""
        live = []
        for pgid in self._groups:
            try:
                os.killpg(pgid, 0)
                live.append(pgid)
            except ProcessLookupError:
                pass
        self._groups = live
        return live

    def _publish(self) -> None:
        now = time.monotonic()
        msg = process_status_t()
        msg.header.utime, msg.header.seq = time.time_ns() // 1000, self._seq
        msg.launch_name, msg.host, msg.launcher_pid = self.launch_set.name, self._host, os.getpid()
        msg.lcm_url, msg.log_dir = self.lcm_url, str(self.log_dir or "")
        msg.processes = [child.info(now) for child in self._children]
        msg.n = len(msg.processes)
        self._bus.publish(STATUS_CHANNEL, msg)
        self._seq += 1
        self._last_publish = now
