"""The server side of an action: goal handles, the goal state machine, heartbeat, policies.

`execute(handle)` runs on a worker thread for each accepted goal. It ends the
goal with `handle.succeed(result)`, `handle.abort(text=...)` or, once
`handle.cancel_requested` is set, `handle.preempted()`. Returning a result
without ending the goal succeeds it; raising aborts it with the error's text.

Policies: "queue" (one goal at a time, later goals wait PENDING and can be
recalled), "preempt" (a new goal preempts the active one and recalls the
waiting ones: one owner of a resource, e.g. an arm) and "parallel".

`inline=True` runs `execute` on the bus's handler thread the moment the goal
arrives, as actionlib's goal callback does: for answers that take no time (a
ping, a state query). It saves the hand-off to a worker thread; a slow
`execute` would hold up every other message of the process.
"""
from __future__ import annotations

import collections
import os
import queue
import threading
import time
import uuid
from typing import Any, Callable

from lcmtypes import (action_feedback_t, action_goal_t, action_result_t, goal_id_t,
                      goal_status_array_t, goal_status_t, header_t)

from rosco.actions.status import SERVER_TRANSITIONS, GoalStatus
from rosco.bus import Bus, RateLimitedWarning
from rosco.channels import ActionSpec
from rosco.clock import Clock

POLICIES = ("queue", "preempt", "parallel")
REMEMBERED_CANCEL_S = 5.0  # a cancel for an unknown id waits this long for its goal
# Status changes go out within this delay, coalesced, from the status thread: off
# the path of a goal's result, which is published at once and carries the status.
STATUS_COALESCE_S = 0.002
# With no goal under way nobody waits on this server's liveness but for a new goal: the
# heartbeat slows to 5 Hz (3.5 beats inside a client's 0.7 s lost timeout), half the traffic of
# the dozen idle servers of a launched set.
IDLE_PERIOD_S = 0.2


class InvalidTransition(RuntimeError):
    """The server's user ended a goal twice or from the wrong state."""


class ServerGoalHandle:
    """One goal as the server sees it."""

    def __init__(self, server: "ActionServer", goal_id: str, stamp: int, client_id: str, goal: Any) -> None:
        self._server = server
        self.id, self.stamp = goal_id, stamp
        self.client_id = client_id
        self.goal = goal
        self.status = GoalStatus.PENDING
        self.text = ""
        self._cancel_requested: threading.Event | None = None
        self.finished_at: float | None = None  # monotonic, for expiry from the status list

    @property
    def cancel_requested(self) -> threading.Event:
        """Set once a cancel arrives. Made on first use: a goal answered at once never looks."""
        if self._cancel_requested is None:
            with self._server._lock:
                if self._cancel_requested is None:
                    self._cancel_requested = threading.Event()
        return self._cancel_requested

    def publish_feedback(self, feedback: Any) -> None:
        self._server._publish_feedback(self, feedback)

    def succeed(self, result: Any = None, text: str = "") -> None:
        self._server._finish(self, "succeed", result, text)

    def abort(self, result: Any = None, text: str = "") -> None:
        self._server._finish(self, "abort", result, text)

    def preempted(self, result: Any = None, text: str = "") -> None:
        self._server._finish(self, "canceled", result, text)

    @property
    def is_done(self) -> bool:
        return self.status.is_terminal

    def status_msg(self) -> goal_status_t:
        msg = goal_status_t()
        msg.goal_id.id, msg.goal_id.stamp = self.id, self.stamp
        msg.status, msg.text = int(self.status), self.text
        return msg


class ActionServer:
    """Serves one action on its five channels."""

    def __init__(self, bus: Bus, clock: Clock, spec: ActionSpec,
                 execute: Callable[[ServerGoalHandle], Any], *,
                 validate: Callable[[Any], str | None] | None = None,
                 policy: str = "queue", heartbeat_hz: float = 10.0,
                 keep_finished_s: float = 5.0, max_finished: int = 100, inline: bool = False) -> None:
        if policy not in POLICIES:
            raise ValueError(f"unknown policy {policy!r}; use one of {POLICIES}")
        if heartbeat_hz < 5.0:
            raise ValueError("the status heartbeat must run at 5 Hz or more")
        self.bus, self.clock, self.spec = bus, clock, spec
        self.execute, self.validate, self.policy, self.inline = execute, validate, policy, inline
        self.server_id = f"{spec.server}-{os.getpid()}-{uuid.uuid4().hex[:8]}"
        self._period = 1.0 / heartbeat_hz
        self._keep_finished_s, self._max_finished = keep_finished_s, max_finished
        self._lock = threading.RLock()
        self._goals: dict[str, ServerGoalHandle] = {}
        self._finished: collections.deque[str] = collections.deque()
        self._pending: queue.SimpleQueue[ServerGoalHandle | None] = queue.SimpleQueue()
        self._busy = 0  # goals being executed by the queue worker
        self._cancelled_ids: dict[str, float] = {}
        self._last_cancel_stamp = 0
        self._seq = 0
        self._changed: dict[str, ServerGoalHandle] = {}
        self._status_due = threading.Condition(self._lock)
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._warn = RateLimitedWarning(bus.log)
        self._subs: list = []

    # -- life cycle -----------------------------------------------------------
    def start(self) -> "ActionServer":
        self._subs = [self.bus.subscribe(self.spec.channel("goal"), action_goal_t, self._on_goal),
                      self.bus.subscribe(self.spec.channel("cancel"), goal_id_t, self._on_cancel)]
        self._spawn(self._heartbeat, "heartbeat")
        if self.policy != "parallel" and not self.inline:
            self._spawn(self._work_queue, "worker")
        return self

    def close(self, grace_s: float = 1.0) -> None:
        """Asks running goals to stop, aborts what is left, then falls silent."""
        with self._lock:
            for handle in self._goals.values():
                if not handle.is_done:
                    self._cancel(handle)
        deadline = time.monotonic() + grace_s
        with self._lock:
            live = [h for h in self._goals.values() if not h.is_done]
        for handle in live:
            while not handle.is_done and time.monotonic() < deadline:
                time.sleep(0.01)
            if not handle.is_done:
                self._finish(handle, "abort", None, "server shutting down")
        for sub in self._subs:
            self.bus.unsubscribe(sub)
        self._stop.set()
        self._pending.put(None)
        for thread in self._threads:
            if thread is not threading.current_thread():
                thread.join(timeout=2.0)

    def _spawn(self, target: Callable[..., None], what: str, *args: Any) -> None:
        thread = threading.Thread(target=target, args=args, daemon=True,
                                  name=f"{self.spec.name}-{what}")
        self._threads.append(thread)
        thread.start()

    # -- incoming -------------------------------------------------------------
    def _on_goal(self, msg: action_goal_t) -> None:
        if msg.server_id and msg.server_id != self.server_id:
            return  # addressed to another instance (e.g. the one before a respawn)
        if not msg.goal_id:
            self._warn.warn("noid", f"action '{self.spec.name}': dropped a goal without an id")
            return
        with self._lock:
            if msg.goal_id in self._goals:
                return  # a client's resend of a goal we already have
            try:
                goal = self.spec.goal.decode(bytes(msg.goal))
            except Exception as exc:
                goal = None
                reason = f"goal payload is not a valid {self.spec.goal.__name__}: {exc}"
            else:
                reason = self.validate(goal) if self.validate else None
            handle = ServerGoalHandle(self, msg.goal_id, msg.goal_stamp, msg.client_id, goal)
            self._goals[handle.id] = handle
            if reason:
                self._transition(handle, "reject", reason)
                self._publish_result(handle, None)
                return
            if self._was_cancelled_early(handle):
                self._transition(handle, "cancel_request", "cancelled before it arrived")
                self._transition(handle, "canceled", "cancelled before it arrived")
                self._publish_result(handle, None)
                return
            if self.policy == "preempt":
                for other in self._goals.values():
                    if other is not handle and not other.is_done:
                        self._cancel(other, "replaced by a newer goal")
            if self.policy != "parallel" and (self._busy or not self._pending.empty()):
                self._status_changed(handle)  # it will wait: say so now, not at the heartbeat
        if self.inline:
            self._run(handle, announce=False)  # ends before anyone could hear it was active
        elif self.policy == "parallel":
            self._spawn(self._run, f"goal-{handle.id}", handle)
        else:
            self._pending.put(handle)

    def _was_cancelled_early(self, handle: ServerGoalHandle) -> bool:
        if 0 < handle.stamp <= self._last_cancel_stamp:
            return True
        if not self._cancelled_ids:
            return False
        now = time.monotonic()
        self._cancelled_ids = {k: t for k, t in self._cancelled_ids.items()
                               if now - t < REMEMBERED_CANCEL_S}
        return self._cancelled_ids.pop(handle.id, None) is not None

    def _on_cancel(self, msg: goal_id_t) -> None:
        with self._lock:
            cancel_all = not msg.id and msg.stamp <= 0
            if msg.id and msg.id not in self._goals:
                self._cancelled_ids[msg.id] = time.monotonic()
            if msg.stamp > self._last_cancel_stamp:
                self._last_cancel_stamp = msg.stamp
            for handle in list(self._goals.values()):
                by_stamp = msg.stamp > 0 and handle.stamp <= msg.stamp
                if not handle.is_done and (cancel_all or handle.id == msg.id or by_stamp):
                    self._cancel(handle)

    def _cancel(self, handle: ServerGoalHandle, text: str = "cancel requested") -> None:
        """Pending goals are recalled at once; active ones are asked to stop."""
        if handle.status in (GoalStatus.PENDING, GoalStatus.ACTIVE):
            self._transition(handle, "cancel_request", text)
            handle.cancel_requested.set()
            if handle.status == GoalStatus.RECALLING:
                self._transition(handle, "canceled", text)
                self._publish_result(handle, None)
            else:
                self._status_changed(handle)

    # -- execution ------------------------------------------------------------
    def _work_queue(self) -> None:
        while not self._stop.is_set():
            handle = self._pending.get()
            if handle is None:
                return
            self._busy = 1
            self._run(handle)
            self._busy = 0

    def _run(self, handle: ServerGoalHandle, announce: bool = True) -> None:
        with self._lock:
            if handle.is_done:
                return  # recalled while it waited
            self._transition(handle, "accept", "")
            if announce:
                self._status_changed(handle)
        try:
            result = self.execute(handle)
        except Exception as exc:
            self.bus.log.exception("action '%s' goal %s failed", self.spec.name, handle.id)
            if not handle.is_done:
                self._finish(handle, "abort", None, f"{type(exc).__name__}: {exc}")
            return
        if not handle.is_done:
            event = "canceled" if handle.status == GoalStatus.PREEMPTING else "succeed"
            self._finish(handle, event, result, "")

    def _finish(self, handle: ServerGoalHandle, event: str, result: Any, text: str) -> None:
        with self._lock:
            self._transition(handle, event, text)
            self._publish_result(handle, result)

    def _transition(self, handle: ServerGoalHandle, event: str, text: str) -> None:
        target = SERVER_TRANSITIONS[event].get(handle.status)
        if target is None:
            raise InvalidTransition(f"action '{self.spec.name}' goal {handle.id}: "
                                    f"cannot {event} a goal that is {handle.status.name}")
        handle.status = target
        if text:
            handle.text = text
        if target.is_terminal:
            handle.finished_at = time.monotonic()
            self._finished.append(handle.id)

    # -- outgoing -------------------------------------------------------------
    def _fill_header(self, header: header_t) -> None:
        self._seq += 1
        header.utime, header.seq = self.clock.now_utime(), self._seq

    def _address(self, msg: action_feedback_t | action_result_t, handle: ServerGoalHandle) -> None:
        """A feedback or result envelope's fields: this server, the goal and its status now."""
        self._seq += 1
        msg.utime, msg.seq, msg.server_id = self.clock.now_utime(), self._seq, self.server_id
        msg.goal_stamp, msg.goal_id = handle.stamp, handle.id
        msg.status, msg.text = int(handle.status), handle.text

    def _publish_result(self, handle: ServerGoalHandle, result: Any) -> None:
        if result is None:
            result = self.spec.result()
        msg = action_result_t()
        self._address(msg, handle)
        msg.result = result.encode()
        msg.size = len(msg.result)
        # The result carries the final status; the status list shows it from the
        # next heartbeat on. So a client never sees "done" before the result.
        self.bus.publish(self.spec.channel("result"), msg)

    def _publish_feedback(self, handle: ServerGoalHandle, feedback: Any) -> None:
        msg = action_feedback_t()
        with self._lock:
            self._address(msg, handle)
        msg.feedback = feedback.encode()
        msg.size = len(msg.feedback)
        self.bus.publish(self.spec.channel("feedback"), msg)

    def _status_changed(self, handle: ServerGoalHandle) -> None:
        with self._lock:
            self._changed[handle.id] = handle
            self._status_due.notify()

    def _publish_status(self, handles: list[ServerGoalHandle] | None = None) -> None:
        """Only `handles` (a change), or every goal known (the heartbeat) when None."""
        complete = handles is None
        with self._lock:
            if complete:
                self._expire_finished()
                handles = list(self._goals.values())
            msg = goal_status_array_t()
            self._fill_header(msg.header)
            msg.server_id, msg.complete = self.server_id, complete
            msg.status_list = [h.status_msg() for h in handles]
            msg.n = len(msg.status_list)
        self.bus.publish(self.spec.channel("status"), msg)

    def _expire_finished(self) -> None:
        now = time.monotonic()
        while self._finished:
            handle = self._goals.get(self._finished[0])
            too_many = len(self._finished) > self._max_finished
            if handle is not None and not too_many and now - handle.finished_at < self._keep_finished_s:
                break
            self._finished.popleft()
            self._goals.pop(handle.id if handle else "", None)

    def _heartbeat(self) -> None:
        """Every goal each period; changed goals (still unfinished) soon after they change.

        Wall time on purpose: liveness must not depend on how fast the sim runs.
        """
        next_beat = time.monotonic()
        while not self._stop.is_set():
            now = time.monotonic()
            if now >= next_beat:
                with self._lock:
                    self._changed.clear()
                self._publish_status(None)
                with self._lock:
                    busy = any(not h.is_done for h in self._goals.values())
                next_beat = now + (self._period if busy else max(self._period, IDLE_PERIOD_S))
                continue
            with self._lock:
                if not self._changed:
                    self._status_due.wait(next_beat - now)
                    continue
            time.sleep(STATUS_COALESCE_S)  # let quick goals finish: their result says it all
            with self._lock:
                changed = [h for h in self._changed.values() if not h.is_done]
                self._changed.clear()
            if changed:
                self._publish_status(changed)
