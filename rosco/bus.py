"""One LCM connection per process, with typed subscriptions that survive bad input.

Every process talks through a `Bus`. A message that does not decode as the
channel's type (malformed bytes, another type's fingerprint) is dropped with a
rate-limited warning that names the channel; the process keeps running.
"""
from __future__ import annotations

import collections
import logging
import os
import queue
import re
import select
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol
from urllib.parse import urlsplit

import lcm

from rosco.channels import port_offset

DEFAULT_LCM_URL = "udpm://239.255.76.67:7667?ttl=0"
# Images are compressed but still span many datagrams; a large kernel receive
# buffer keeps a burst of fragments from being dropped (LCM drops the whole message).
RECV_BUF_BYTES = 4 * 1024 * 1024
DISPATCH_TIMEOUT_MS = 10        # how often the handler thread looks for a stop or a subscription change
CHANGE_WAIT_S = 5.0


class LcmMessage(Protocol):
    """What lcm-gen's Python classes offer."""

    def encode(self) -> bytes: ...

    @classmethod
    def decode(cls, data: bytes) -> "LcmMessage": ...


def lcm_url(explicit: str | None = None) -> str:
    """The URL every tool uses: explicit, else $LCM_DEFAULT_URL, else LCM's default."""
    return explicit or os.environ.get("LCM_DEFAULT_URL") or DEFAULT_LCM_URL


class RateLimitedWarning:
    """Logs the first occurrence at once and then at most one line per period, with a count."""

    def __init__(self, logger: logging.Logger, period_s: float = 5.0) -> None:
        self._logger = logger
        self._period_s = period_s
        self._last: dict[str, float] = {}
        self._suppressed: dict[str, int] = {}
        self._lock = threading.Lock()

    def warn(self, key: str, message: str) -> None:
        now = time.monotonic()
        with self._lock:
            last = self._last.get(key)
            if last is not None and now - last < self._period_s:
                self._suppressed[key] = self._suppressed.get(key, 0) + 1
                return
            suppressed = self._suppressed.pop(key, 0)
            self._last[key] = now
        more = f" ({suppressed} more since the last warning)" if suppressed else ""
        self._logger.warning("%s%s", message, more)


@dataclass
class Subscription:
    channel: str
    msg_type: type
    handler: Callable[[Any], None]
    dropped: int = 0
    received: int = 0
    _lcm_sub: Any = field(default=None, repr=False)
    _lc: Any = field(default=None, repr=False)


class Bus:
    """A process's LCM connection: publish, typed subscribe, and a handler thread."""

    def __init__(self, name: str, url: str | None = None) -> None:
        self.name = name
        self.url = lcm_url(url)
        self.log = logging.getLogger(f"rosco.{name}")
        self._lcs: dict[int, lcm.LCM] = {}       # port offset -> connection, opened on first use
        self._lcs_lock = threading.Lock()
        self._listeners: collections.Counter[int] = collections.Counter()  # subscriptions per port
        self._listened: list[lcm.LCM] = []         # the connections of those ports, for _dispatch
        self._warn = RateLimitedWarning(self.log)
        self._subs: list[Subscription] = []
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._changes: queue.Queue[tuple[Callable[[], None], threading.Event]] = queue.Queue()
        self._changes_lock = threading.Lock()
        self._change_queued = threading.Event()

    def _lc_for_port(self, offset: int) -> lcm.LCM:
        """The connection of a port; a stream's port is opened only once this process
        publishes or subscribes there, so the others never receive its datagrams."""
        lc = self._lcs.get(offset)
        if lc is None:
            with self._lcs_lock:
                lc = self._lcs.get(offset)
                if lc is None:
                    lc = self._lcs[offset] = lcm.LCM(_with_receive_buffer(stream_url(self.url, offset)))
        return lc

    def publish(self, channel: str, msg: LcmMessage) -> None:
        self._lc_for_port(port_offset(channel)).publish(channel, msg.encode())

    def publish_raw(self, channel: str, data: bytes) -> None:
        self._lc_for_port(port_offset(channel)).publish(channel, data)

    def subscribe(self, channel: str, msg_type: type, handler: Callable[[Any], None],
                  queue_capacity: int | None = None) -> Subscription:
        """Calls handler(decoded message) on the handler thread; undecodable data is dropped."""
        sub = Subscription(channel, msg_type, handler)

        def on_message(chan: str, data: bytes) -> None:
            try:
                msg = msg_type.decode(data)
            except Exception as exc:  # any decoder failure means bad input, not a bug here
                sub.dropped += 1
                self._warn.warn(f"decode:{chan}", f"dropped a message on channel '{chan}': "
                                f"not a valid {msg_type.__name__} ({type(exc).__name__}: {exc})")
                return
            sub.received += 1
            try:
                handler(msg)
            except Exception:
                self.log.exception("handler for channel '%s' failed", chan)

        def add() -> None:
            sub._lc = self._listen(channel)
            sub._lcm_sub = sub._lc.subscribe(_exact(channel), on_message)
            if queue_capacity is not None:
                sub._lcm_sub.set_queue_capacity(queue_capacity)

        self._subs.append(sub)
        self._on_handler_thread(add)
        return sub

    def subscribe_raw(self, channel: str, handler: Callable[[str, bytes], None]) -> Subscription:
        """Undecoded bytes, for tools that handle any type (benchmarks, fuzzing, logs)."""
        sub = Subscription(channel, bytes, lambda _data: None)

        def add() -> None:
            sub._lc = self._listen(channel)
            sub._lcm_sub = sub._lc.subscribe(_exact(channel), handler)

        self._on_handler_thread(add)
        return sub

    def unsubscribe(self, sub: Subscription) -> None:
        if sub in self._subs:
            self._subs.remove(sub)

        def remove() -> None:
            sub._lc.unsubscribe(sub._lcm_sub)
            offset = port_offset(sub.channel)
            self._listeners[offset] -= 1
            if not self._listeners[offset]:
                self._listened = [lc for lc in self._listened if lc is not sub._lc]
                if offset:
                    # LCM keeps reading a port it once listened on: dropping its last
                    # reference (lcm_destroy) is the only way to stop that. (Port 0, where
                    # subscriptions come and go all the time, stays open.)
                    with self._lcs_lock:
                        self._lcs.pop(offset, None)
            sub._lc = sub._lcm_sub = None

        self._on_handler_thread(remove)

    def _listen(self, channel: str) -> lcm.LCM:
        """Counts a subscription on the channel's port (on the handler thread, as all changes)."""
        offset = port_offset(channel)
        lc = self._lc_for_port(offset)
        self._listeners[offset] += 1
        if self._listeners[offset] == 1:
            self._listened = [*self._listened, lc]
        return lc

    def _on_handler_thread(self, change: Callable[[], None]) -> None:
        """Runs a change of the subscriptions where no dispatch can be under way.

        lcm 1.5.3 is not safe against a thread (un)subscribing while another one dispatches
        (lcm-proj/lcm#619: a use-after-free, the executive died of SIGSEGV; regression test
        in tests/test_bus.py), nor against a handler removing itself (lcm-proj/lcm#621). So
        once the handler thread runs, it makes every change itself between two dispatches:
        other threads wait for it; a handler's own change runs right after it returns.
        """
        if self._thread is None:
            with self._changes_lock:
                change()
            return
        done = threading.Event()
        self._changes.put((change, done))
        self._change_queued.set()
        if threading.current_thread() is self._thread:
            return
        deadline = time.monotonic() + CHANGE_WAIT_S
        while not done.wait(DISPATCH_TIMEOUT_MS / 1e3):
            if self._thread is None:          # it stopped meanwhile: nothing dispatches any more
                self._run_changes()
            elif time.monotonic() > deadline:
                raise RuntimeError(f"bus '{self.name}': the handler thread took no subscription change "
                                   f"within {CHANGE_WAIT_S:g} s")

    def on_handler_thread(self) -> bool:
        """True in a handler: waiting there for a message would wait forever."""
        return threading.current_thread() is self._thread

    @property
    def subscriptions(self) -> list[Subscription]:
        return list(self._subs)

    def start(self) -> "Bus":
        """Starts the thread that dispatches incoming messages to handlers."""
        if self._thread is None:
            self._thread = threading.Thread(target=self._spin, name=f"lcm-{self.name}", daemon=True)
            self._thread.start()
        return self

    def _spin(self) -> None:
        while not self._stop.is_set():
            try:
                self._dispatch()
            except Exception:
                self.log.exception("LCM dispatch failed")
            self._run_changes()
        self._thread = None
        self._run_changes()

    def _dispatch(self) -> None:
        """Handles what arrived on any port listened on, waiting at most DISPATCH_TIMEOUT_MS.

        Only those: asking a publish-only connection for its fileno would make LCM open
        its receive socket, and the process would hear everything it sends there."""
        lcs = self._listened
        if not lcs:              # nothing to hear: wait for a subscription (or the stop)
            self._change_queued.wait(DISPATCH_TIMEOUT_MS / 1e3)
            self._change_queued.clear()
            return
        if len(lcs) == 1:
            lcs[0].handle_timeout(DISPATCH_TIMEOUT_MS)
            return
        ready, _, _ = select.select(lcs, [], [], DISPATCH_TIMEOUT_MS / 1e3)
        for lc in ready:
            lc.handle_timeout(0)

    def _run_changes(self) -> None:
        while not self._changes.empty():     # checked first: this runs after every message
            try:
                change, done = self._changes.get_nowait()
            except queue.Empty:
                return
            with self._changes_lock:
                change()
            done.set()

    def close(self) -> None:
        self._stop.set()
        self._change_queued.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)
        self._thread = None

    def __enter__(self) -> "Bus":
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()


def stream_url(url: str, offset: int) -> str:
    """The URL of a port offset: udpm's port plus the offset; other providers are one bus."""
    if offset == 0 or not url.startswith("udpm://"):
        return url
    parts = urlsplit(url)
    port = (parts.port or urlsplit(DEFAULT_LCM_URL).port) + offset
    return parts._replace(netloc=f"{parts.hostname}:{port}").geturl()


def _with_receive_buffer(url: str) -> str:
    if not url.startswith("udpm://") or "recv_buf_size" in url:
        return url
    return f"{url}{'&' if '?' in url else '?'}recv_buf_size={RECV_BUF_BYTES}"


def _exact(channel: str) -> str:
    """LCM subscribes by regular expression; channels here are matched literally."""
    return re.escape(channel)
