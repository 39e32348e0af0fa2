"""What every ROSCo process does at start: logging, a Bus, a clock, and clean stop on signals."""
from __future__ import annotations

import faulthandler
import logging
import os
import signal
import sys
import threading

from rosco.bus import Bus
from rosco.clock import Clock


# Libraries whose INFO lines are noise in a process log (transitions logs every callback).
QUIET_LOGGERS = ("transitions",)


def setup_logging(name: str) -> logging.Logger:
    level = os.environ.get("ROSCO_LOG_LEVEL", "INFO").upper()
    logging.basicConfig(level=level, stream=sys.stderr,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    for quiet in QUIET_LOGGERS:
        logging.getLogger(quiet).setLevel(max(logging.WARNING, logging.getLogger().level))
    return logging.getLogger(f"rosco.{name}")


class ProcessContext:
    """A process's bus, clock and stop event; SIGINT/SIGTERM set the stop event."""

    def __init__(self, name: str) -> None:
        self.name = name
        faulthandler.enable()    # a crash in a C extension leaves every thread's stack in the log
        self.log = setup_logging(name)
        self.bus = Bus(name)
        self.clock = Clock(self.bus)
        self.stop = threading.Event()
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._on_signal)

    def _on_signal(self, signum: int, _frame: object) -> None:
        self.log.info("received %s, stopping", signal.Signals(signum).name)
        self.stop.set()

    def spin(self) -> None:
        """Dispatches messages until a signal asks the process to stop."""
        self.bus.start()
        while not self.stop.wait(0.5):
            pass

    def close(self) -> None:
        self.bus.close()
