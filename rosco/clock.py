"""Time for every process: sim time when the simulator publishes a clock, wall time otherwise.

The simulator may run faster or slower than real time, so services never call
`time.sleep`: they sleep, rate-limit and time out on this clock. The mode comes
from $ROSCO_CLOCK: "auto" (default: wall time until the first sim clock message,
sim time from then on), "sim" (wait for the sim clock) or "wall".

Liveness checks between processes (action heartbeats) deliberately use wall
time instead: a server that is dead stays dead however fast the simulator runs.
"""
from __future__ import annotations

import heapq
import math
import os
import threading
import time
from typing import Callable

from lcmtypes import sim_clock_t

from rosco.bus import Bus

SIM_CLOCK_CHANNEL = "clock"
_MODES = ("auto", "sim", "wall")


class Clock:
    """now(), sleep(), rate loops and timeouts on the process's time base."""

    def __init__(self, bus: Bus | None = None, mode: str | None = None) -> None:
        mode = mode or os.environ.get("ROSCO_CLOCK", "auto")
        if mode not in _MODES:
            raise ValueError(f"ROSCO_CLOCK={mode!r}: use one of {', '.join(_MODES)}")
        if mode != "wall" and bus is None:
            raise ValueError(f"clock mode {mode!r} needs a bus to hear the sim clock on")
        self.mode = mode
        self._sim_utime: int | None = None
        self._rtf = 1.0
        self._cond = threading.Condition()
        self._targets: list[int] = []     # heap: the sim times sleepers wait for
        self._bus = bus
        if bus is not None and mode != "wall":
            bus.subscribe(SIM_CLOCK_CHANNEL, sim_clock_t, self._on_clock)

    @classmethod
    def driven(cls) -> "Clock":
        """Sim time set by `advance` in this process: the simulator's own clock, which would
        otherwise decode every clock message it publishes."""
        clock = cls(None, "wall")
        clock.mode = "sim"
        return clock

    def advance(self, utime: int) -> None:
        with self._cond:
            first = self._sim_utime is None
            self._sim_utime = utime
            self._wake_due(first)

    def _wake_due(self, first: bool) -> None:
        """Wakes the sleepers only when one's time came (or the first sim time arrived): a clock
        at 120 Hz of sim time would otherwise wake every sleeping thread of a process each tick."""
        if first or (self._targets and self._targets[0] <= self._sim_utime):
            self._cond.notify_all()

    def _on_clock(self, msg: sim_clock_t) -> None:
        if msg.utime < 0 or not math.isfinite(msg.real_time_factor) or msg.real_time_factor < 0:
            self._bus.log.warning("ignored a sim clock message with utime %d, real-time factor %s",
                                  msg.utime, msg.real_time_factor)
            return
        with self._cond:
            first = self._sim_utime is None
            if first or msg.utime >= self._sim_utime:
                self._sim_utime = msg.utime
                self._rtf = msg.real_time_factor or self._rtf
            self._wake_due(first)

    @property
    def is_sim(self) -> bool:
        return self.mode == "sim" or (self.mode == "auto" and self._sim_utime is not None)

    def wait_for_sim(self, timeout_wall_s: float) -> bool:
        """Blocks until a sim clock message arrived (wall-time bound)."""
        with self._cond:
            return self._cond.wait_for(lambda: self._sim_utime is not None, timeout_wall_s)

    def now(self) -> float:
        """Seconds on this process's time base."""
        return self.now_utime() / 1e6

    def now_utime(self) -> int:
        if self.is_sim:
            return self._sim_utime or 0
        return time.time_ns() // 1000

    def sleep(self, seconds: float, stop: threading.Event | None = None) -> bool:
        """Sleeps on the clock; returns False early if `stop` is set."""
        if seconds <= 0:
            return not (stop and stop.is_set())
        if not self.is_sim:
            waiter = stop or threading.Event()
            return not waiter.wait(seconds)
        target = self.now_utime() + int(seconds * 1e6)
        with self._cond:
            heapq.heappush(self._targets, target)
            try:
                while (self._sim_utime or 0) < target:
                    if stop is not None and stop.is_set():
                        return False
                    # Short wall waits so a stop request or a stalled sim is noticed.
                    self._cond.wait(timeout=0.05)
            finally:
                self._targets.remove(target)
                heapq.heapify(self._targets)
        return not (stop and stop.is_set())

    def wait_until(self, predicate: Callable[[], bool], timeout: float,
                   poll: float = 0.01, stop: threading.Event | None = None) -> bool:
        """True as soon as predicate() holds; False once `timeout` clock seconds pass."""
        deadline = self.now() + timeout
        while True:
            if predicate():
                return True
            remaining = deadline - self.now()
            if remaining <= 0 or (stop is not None and stop.is_set()):
                return False
            self.sleep(min(poll, remaining), stop)

    def rate(self, hz: float) -> "Rate":
        return Rate(self, hz)


class Rate:
    """Fixed-rate loops on the clock; a late iteration starts the next period now."""

    def __init__(self, clock: Clock, hz: float) -> None:
        if hz <= 0:
            raise ValueError(f"rate must be positive, got {hz} Hz")
        self._clock = clock
        self.period = 1.0 / hz
        self._next = clock.now() + self.period

    def sleep(self, stop: threading.Event | None = None) -> bool:
        now = self._clock.now()
        if now > self._next + self.period:
            self._next = now
        elif self._next - now > self.period:
            # The clock went back (it switched from wall to sim time, or the sim restarted).
            self._next = now + self.period
        ok = self._clock.sleep(self._next - now, stop)
        self._next += self.period
        return ok
