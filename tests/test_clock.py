"""The clock follows a sim clock on the bus when there is one, wall time otherwise."""
from __future__ import annotations

import threading
import time
from typing import Iterator

import pytest
from lcmtypes import sim_clock_t

from rosco.bus import Bus
from rosco.clock import SIM_CLOCK_CHANNEL, Clock
from tests.support import wait_for


class FakeSimulator:
    """Publishes a sim clock over real LCM that runs `rtf` times faster than the wall."""

    def __init__(self, rtf: float, start_s: float = 100.0) -> None:
        self.rtf, self.sim_s = rtf, start_s
        self.running = threading.Event()
        self.running.set()
        self._stop = threading.Event()
        self._bus = Bus("fake-sim")
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        last = time.monotonic()
        while not self._stop.wait(0.001):
            now = time.monotonic()
            if self.running.is_set():
                self.sim_s += (now - last) * self.rtf
                msg = sim_clock_t()
                msg.utime, msg.real_time_factor = int(self.sim_s * 1e6), self.rtf
                self._bus.publish(SIM_CLOCK_CHANNEL, msg)
            last = now

    def close(self) -> None:
        self._stop.set()
        self._thread.join()


@pytest.fixture
def bus() -> Iterator[Bus]:
    with Bus("clock-test") as b:
        yield b


@pytest.fixture
def fast_sim() -> Iterator[FakeSimulator]:
    sim = FakeSimulator(rtf=10.0)
    yield sim
    sim.close()


def test_wall_clock_without_a_simulator(bus):
    clock = Clock(bus)
    assert not clock.is_sim
    assert abs(clock.now() - time.time()) < 0.5
    before = time.monotonic()
    assert clock.sleep(0.05)
    assert time.monotonic() - before >= 0.05


def test_auto_clock_switches_to_sim_time_when_the_simulator_speaks(bus, fast_sim):
    clock = Clock(bus)
    assert clock.wait_for_sim(2.0)
    assert clock.is_sim
    assert 100.0 <= clock.now() < 1000.0  # the simulator's time, not 1.7e9 s of wall time


def test_sleep_and_rate_follow_a_faster_than_real_time_sim(bus, fast_sim):
    clock = Clock(bus, mode="sim")
    assert clock.wait_for_sim(2.0)
    wall_start, sim_start = time.monotonic(), clock.now()
    assert clock.sleep(2.0)
    assert clock.now() - sim_start >= 2.0
    # 2 s of sim time at 10x takes about 0.2 s of wall time; far less than 2 s in any case.
    assert time.monotonic() - wall_start < 1.5
    rate, ticks, sim_start = clock.rate(10.0), 0, clock.now()
    while clock.now() - sim_start < 1.0:
        rate.sleep()
        ticks += 1
    assert 8 <= ticks <= 12


def test_a_stalled_sim_does_not_hang_a_sleeper_that_is_asked_to_stop(bus, fast_sim):
    clock = Clock(bus, mode="sim")
    assert clock.wait_for_sim(2.0)
    fast_sim.running.clear()
    stop = threading.Event()
    threading.Timer(0.2, stop.set).start()
    assert clock.sleep(5.0, stop) is False


def test_wait_until_times_out_on_the_clock(bus):
    clock = Clock(bus, mode="wall")
    assert clock.wait_until(lambda: True, timeout=1.0)
    assert not clock.wait_until(lambda: False, timeout=0.05)


def test_an_unknown_clock_mode_is_a_clear_error(bus, monkeypatch):
    monkeypatch.setenv("ROSCO_CLOCK", "fast")
    with pytest.raises(ValueError, match="ROSCO_CLOCK='fast'"):
        Clock(bus)


def test_a_negative_sim_time_is_ignored_not_followed(bus):
    """Regression: fuzzed clock bytes decoding to utime -1 used to switch processes to sim time."""
    clock = Clock(bus)
    clock_sub = next(s for s in bus.subscriptions if s.channel == SIM_CLOCK_CHANNEL)
    bogus = sim_clock_t()
    bogus.utime, bogus.real_time_factor = -1, 1.0
    with Bus("bogus-sim") as sender:
        assert wait_for(lambda: sender.publish(SIM_CLOCK_CHANNEL, bogus) or clock_sub.received, 2)
    assert not clock.is_sim
    assert abs(clock.now() - time.time()) < 0.5


def test_a_rate_made_before_the_sim_clock_speaks_follows_it_afterwards(bus, fast_sim):
    """Regression: a rate loop made in wall time waited ~1.7e9 s once the sim clock took over."""
    fast_sim.running.clear()
    clock = Clock(bus)
    rate = clock.rate(20.0)  # in wall time: the sim has said nothing to this clock yet
    fast_sim.running.set()
    assert clock.wait_for_sim(2.0)
    ticks = 0
    stop = threading.Event()
    threading.Timer(5.0, stop.set).start()
    while ticks < 5 and rate.sleep(stop):
        ticks += 1
    assert ticks == 5
    stop.set()


def test_sleepers_wake_when_their_time_comes_not_at_every_tick():
    """Regression: every clock message woke every sleeping thread of a process (120 Hz of sim
    time, times the real-time factor, times the threads), a fifth of an idle service's CPU."""
    clock = Clock.driven()
    clock.advance(1_000_000)
    notified = []
    wake = clock._cond.notify_all
    clock._cond.notify_all = lambda: (notified.append(clock.now()), wake())
    woke = []
    sleeper = threading.Thread(target=lambda: woke.append((clock.sleep(0.5), clock.now())))
    sleeper.start()
    assert wait_for(lambda: clock._targets, 2)
    for tick in range(1, 121):                         # 120 ticks of 10 ms: 1.2 s of sim time
        clock.advance(1_000_000 + tick * 10_000)
        if woke:
            break
        time.sleep(0.002)
    sleeper.join(2)
    assert woke and woke[0][0] and 1.5 <= woke[0][1] < 1.6, woke
    assert len(notified) <= 2, notified                # the tick that reached 1.5 s, not the 50 before it
    assert not clock._targets
