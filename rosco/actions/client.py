"""The client side of an action: goal handles, the comm state machine, and LOST.

Callbacks (feedback, done) run on the bus's handler thread, or on the client's
watchdog thread when a goal is declared LOST; keep them short.
"""
from __future__ import annotations

import enum
import itertools
import os
import threading
import time
import uuid
from typing import Any, Callable

from lcmtypes import action_feedback_t, action_goal_t, action_result_t, goal_id_t, goal_status_array_t

from rosco.actions.status import GoalStatus
from rosco.bus import Bus
from rosco.channels import ActionSpec
from rosco.clock import Clock
from rosco.errors import UserError

DEFAULT_LOST_TIMEOUT_S = 0.7   # 7 missed heartbeats at the default 10 Hz
RESEND_PERIOD_S = 0.25         # an unacknowledged goal is sent again (same id) this often
_ids = itertools.count(1)


class ActionServerUnavailable(UserError):
    """No server answered for the action: the goal was not sent."""


class CommState(enum.Enum):
    WAITING_FOR_GOAL_ACK = "waiting for goal ack"
    PENDING = "pending"
    ACTIVE = "active"
    WAITING_FOR_RESULT = "waiting for result"
    WAITING_FOR_CANCEL_ACK = "waiting for cancel ack"
    RECALLING = "recalling"
    PREEMPTING = "preempting"
    DONE = "done"
    LOST = "lost"


C, S = CommState, GoalStatus
# States a status report cannot move a goal back out of (a cancel is on its way).
_CANCELLING = {C.WAITING_FOR_CANCEL_ACK, C.RECALLING, C.PREEMPTING}
_FINISHED = {C.WAITING_FOR_RESULT, C.DONE, C.LOST}


class ClientGoalHandle:
    """One goal as its client sees it; `wait()` returns once it is DONE or LOST."""

    def __init__(self, client: "ActionClient", goal_id: str, stamp: int, server_id: str,
                 envelope: action_goal_t, feedback_cb: Callable[[Any], None] | None,
                 done_cb: Callable[["ClientGoalHandle"], None] | None) -> None:
        self._client = client
        self.id, self.stamp, self.server_id = goal_id, stamp, server_id
        self.comm_state = CommState.WAITING_FOR_GOAL_ACK
        self.status: GoalStatus | None = None
        self.text = ""
        self.result: Any = None
        self.feedback: Any = None
        self._envelope = envelope
        self._feedback_cb, self._done_cb = feedback_cb, done_cb
        self._done = threading.Event()
        self._sent_at = self._resent_at = time.monotonic()
        self._finished_at: float | None = None

    def wait(self, timeout: float | None = None) -> bool:
        """True once the goal is DONE or LOST (wall-time bound)."""
        return self._done.wait(timeout)

    @property
    def is_done(self) -> bool:
        return self._done.is_set()

    def cancel(self) -> None:
        self._client._cancel_handle(self)

    def __repr__(self) -> str:
        status = self.status.name if self.status is not None else "-"
        return f"<goal {self.id} {self.comm_state.name} {status} {self.text!r}>"


class ActionClient:
    """Sends goals to one action and follows them to DONE or LOST."""

    def __init__(self, bus: Bus, clock: Clock, spec: ActionSpec, *,
                 lost_timeout: float = DEFAULT_LOST_TIMEOUT_S) -> None:
        self.bus, self.clock, self.spec = bus, clock, spec
        self.lost_timeout = lost_timeout
        self.client_id = f"{bus.name}-{os.getpid()}-{uuid.uuid4().hex[:6]}"
        self._lock = threading.Lock()
        self._heard: dict[str, float] = {}   # server_id -> monotonic time last heard
        self._newest: tuple[float, str] = (float("-inf"), "")   # the server heard last, and when
        self._server_seen = threading.Condition(self._lock)
        self._handles: dict[str, ClientGoalHandle] = {}
        self._stop = threading.Event()
        self._subs = [
            bus.subscribe(spec.channel("status"), goal_status_array_t, self._on_status),
            bus.subscribe(spec.channel("feedback"), action_feedback_t, self._on_feedback),
            bus.subscribe(spec.channel("result"), action_result_t, self._on_result),
        ]
        self._watchdog = threading.Thread(target=self._watch, daemon=True,
                                          name=f"{spec.name}-client-watchdog")
        self._watchdog.start()

    def close(self) -> None:
        self._stop.set()
        for sub in self._subs:
            self.bus.unsubscribe(sub)
        self._watchdog.join(timeout=2.0)

    # -- servers --------------------------------------------------------------
    def live_server(self) -> str | None:
        """The most recently heard server instance that is still alive, if any.

        The one heard last is the newest; if it is silent, every other one is too.
        """
        heard_at, server_id = self._newest
        return server_id if time.monotonic() - heard_at < self.lost_timeout else None

    def wait_for_server(self, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while self.live_server() is None:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return False
            with self._lock:
                self._server_seen.wait(min(remaining, 0.1))
        return True

    # -- goals ----------------------------------------------------------------
    def send_goal(self, goal: Any, *, feedback_cb: Callable[[Any], None] | None = None,
                  done_cb: Callable[[ClientGoalHandle], None] | None = None,
                  server_timeout: float = 5.0) -> ClientGoalHandle:
        """Sends to the live server; waits up to `server_timeout` s for one to appear."""
        if not isinstance(goal, self.spec.goal):
            raise TypeError(f"action '{self.spec.name}' takes a {self.spec.goal.__name__}, "
                            f"not a {type(goal).__name__}")
        server_id = self.live_server()
        if server_id is None:
            if not self.wait_for_server(server_timeout):
                raise ActionServerUnavailable(
                    f"no server for action '{self.spec.name}' answered within {server_timeout:g} s "
                    f"on {self.bus.url}: is '{self.spec.server}' running? (see `rosco ps`)")
            server_id = self.live_server() or ""
        stamp = self.clock.now_utime()
        envelope = action_goal_t()
        envelope.goal_stamp, envelope.goal_id = stamp, f"{self.client_id}-{next(_ids)}"
        envelope.client_id, envelope.server_id = self.client_id, server_id
        envelope.goal = goal.encode()
        envelope.size = len(envelope.goal)
        handle = ClientGoalHandle(self, envelope.goal_id, stamp, server_id, envelope,
                                  feedback_cb, done_cb)
        with self._lock:
            self._handles[handle.id] = handle
        self.bus.publish(self.spec.channel("goal"), envelope)
        return handle

    def call(self, goal: Any, timeout: float | None = None, **kwargs: Any) -> ClientGoalHandle:
        """Sends a goal and waits for it; on timeout, cancels it and waits for the cancel."""
        handle = self.send_goal(goal, **kwargs)
        if not handle.wait(timeout):
            handle.cancel()
            handle.wait(self.lost_timeout + 1.0)
        return handle

    def cancel_all(self) -> None:
        self.bus.publish(self.spec.channel("cancel"), goal_id_t())

    def cancel_goals_at_and_before(self, stamp_utime: int) -> None:
        msg = goal_id_t()
        msg.stamp = stamp_utime
        self.bus.publish(self.spec.channel("cancel"), msg)

    def _cancel_handle(self, handle: ClientGoalHandle) -> None:
        with self._lock:
            if handle.comm_state in _FINISHED:
                return
            if handle.comm_state in (C.WAITING_FOR_GOAL_ACK, C.PENDING, C.ACTIVE):
                handle.comm_state = C.WAITING_FOR_CANCEL_ACK
        msg = goal_id_t()
        msg.id = handle.id
        self.bus.publish(self.spec.channel("cancel"), msg)

    # -- incoming -------------------------------------------------------------
    def _heard_from(self, server_id: str) -> None:
        now = time.monotonic()
        self._heard[server_id] = now
        self._newest = (now, server_id)

    def _on_status(self, msg: goal_status_array_t) -> None:
        with self._lock:
            self._heard_from(msg.server_id)
            self._server_seen.notify_all()
            listed = set()
            for status in msg.status_list:
                handle = self._handles.get(status.goal_id.id)
                if handle is None or handle.server_id != msg.server_id:
                    continue
                listed.add(handle.id)
                handle.text = status.text or handle.text
                self._apply_status(handle, GoalStatus.of(status.status))
            if msg.complete:
                # Only a goal the server has acknowledged can be forgotten: a heartbeat built
                # before the goal arrived does not list it yet.
                forgotten = [h for h in self._handles.values()
                             if h.server_id == msg.server_id and h.id not in listed and h.status is not None
                             and h.comm_state not in _FINISHED]
            else:
                forgotten = []
        for handle in forgotten:
            self._declare_lost(handle, "the server no longer lists this goal")

    def _apply_status(self, handle: ClientGoalHandle, status: GoalStatus) -> None:
        if handle.comm_state in _FINISHED:
            return
        handle.status = status
        if status.is_terminal:
            handle.comm_state = C.WAITING_FOR_RESULT
            handle._finished_at = time.monotonic()
        elif status == S.RECALLING:
            handle.comm_state = C.RECALLING
        elif status == S.PREEMPTING:
            handle.comm_state = C.PREEMPTING
        elif handle.comm_state not in _CANCELLING:
            handle.comm_state = C.ACTIVE if status == S.ACTIVE else C.PENDING

    def _on_feedback(self, msg: action_feedback_t) -> None:
        handle = self._handles.get(msg.goal_id)
        if handle is None or handle.server_id != msg.server_id or handle.is_done:
            return
        self._heard_from(msg.server_id)
        try:
            handle.feedback = self.spec.feedback.decode(bytes(msg.feedback))
        except Exception as exc:
            self.bus.log.warning("action '%s': undecodable feedback for %s: %s",
                                 self.spec.name, handle.id, exc)
            return
        if handle._feedback_cb is not None:
            handle._feedback_cb(handle.feedback)

    def _on_result(self, msg: action_result_t) -> None:
        with self._lock:
            handle = self._handles.get(msg.goal_id)
            if handle is None or handle.server_id != msg.server_id or handle.is_done:
                return
            self._heard_from(msg.server_id)
            try:
                handle.result = self.spec.result.decode(bytes(msg.result))
            except Exception as exc:
                handle.result = None
                handle.text = f"result payload is not a valid {self.spec.result.__name__}: {exc}"
            else:
                handle.text = msg.text
            handle.status = GoalStatus.of(msg.status)
            handle.comm_state = C.DONE
            del self._handles[handle.id]
        self._complete(handle)

    def _declare_lost(self, handle: ClientGoalHandle, why: str) -> None:
        with self._lock:
            if handle.is_done or self._handles.pop(handle.id, None) is None:
                return
            handle.comm_state, handle.status = C.LOST, GoalStatus.LOST
            handle.text = f"goal lost: {why}"
        self.bus.log.warning("action '%s': goal %s lost: %s", self.spec.name, handle.id, why)
        self._complete(handle)

    def _complete(self, handle: ClientGoalHandle) -> None:
        handle._done.set()
        if handle._done_cb is not None:
            try:
                handle._done_cb(handle)
            except Exception:
                self.bus.log.exception("done callback of action '%s' failed", self.spec.name)

    # -- watchdog -------------------------------------------------------------
    def _watch(self) -> None:
        """Declares goals LOST when their server falls silent; resends unacknowledged goals."""
        period = min(0.05, self.lost_timeout / 4)
        while not self._stop.wait(period):
            now = time.monotonic()
            resend, lost, resultless = [], [], []
            with self._lock:
                for handle in self._handles.values():
                    silent_for = now - self._heard.get(handle.server_id, handle._sent_at)
                    if silent_for > self.lost_timeout:
                        lost.append((handle, f"server '{handle.server_id}' has been silent for "
                                             f"{silent_for:.2f} s (dead or restarted?)"))
                    elif (handle.comm_state == C.WAITING_FOR_RESULT and handle._finished_at
                          and now - handle._finished_at > self.lost_timeout):
                        resultless.append(handle)
                    elif (handle.comm_state in (C.WAITING_FOR_GOAL_ACK, C.WAITING_FOR_CANCEL_ACK)
                          and handle.status is None and now - handle._resent_at > RESEND_PERIOD_S):
                        handle._resent_at = now
                        resend.append(handle)
                for handle in resultless:
                    # The status says how it ended; only the result's payload is missing.
                    del self._handles[handle.id]
                    handle.comm_state = C.DONE
                    handle.text = f"{handle.text} (its result message never arrived)".strip()
            for handle in resend:
                self.bus.publish(self.spec.channel("goal"), handle._envelope)
            for handle in resultless:
                self._complete(handle)
            for handle, why in lost:
                self._declare_lost(handle, why)
