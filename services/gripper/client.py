"""The gripper service as its callers (executive blocks, benchmarks, tests) see it.

    gripper = Gripper(bus, clock)
    outcome = gripper.close("right", effort=40)        # blocks; outcome.holding, outcome.gap
    watch = gripper.start_wait("right", ["contact"])   # the gripper_event container's half
    ... run the child node ...; watch.wait(); gripper.event_outcome(watch)

Waits are bounded by the server's sim-time timeouts and by the action layer's LOST
detection, so no call hangs on a dead service.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable

from lcmtypes import gripper_goal_t, gripper_wait_goal_t

from rosco.actions import ActionClient, ClientGoalHandle, GoalStatus
from rosco.bus import Bus
from rosco.channels import GRIPPER, GRIPPER_WAIT_FOR_EVENT
from rosco.clock import Clock
from services.gripper.detect import BUMP, CONTACT, EVENT_KINDS, SLIP
from services.gripper.service import MAX_GAP_M


@dataclass(frozen=True)
class MoveOutcome:
    status: GoalStatus
    text: str
    gap: float          # m
    holding: bool

    @property
    def succeeded(self) -> bool:
        return self.status is GoalStatus.SUCCEEDED


@dataclass(frozen=True)
class EventOutcome:
    status: GoalStatus
    text: str
    kind: str = ""      # "" when nothing was detected
    magnitude: float = 0.0
    threshold: float = 0.0
    finger: str = ""
    stamp: float = 0.0  # sim s of the sensor sample that showed it

    @property
    def detected(self) -> bool:
        return self.status is GoalStatus.SUCCEEDED and bool(self.kind)


class Gripper:
    """Blocking and non-blocking calls of the `gripper` and `gripper/wait_for_event` actions."""

    def __init__(self, bus: Bus, clock: Clock) -> None:
        self._moves = ActionClient(bus, clock, GRIPPER)
        self._waits = ActionClient(bus, clock, GRIPPER_WAIT_FOR_EVENT)

    def shutdown(self) -> None:
        """Closes the action clients (`close` is the gripper's)."""
        self._moves.close()
        self._waits.close()

    # -- motion ----------------------------------------------------------------
    def start_move(self, side: str, gap: float, effort: float = 0.0, timeout_s: float = 0.0,
                   server_timeout: float = 5.0) -> ClientGoalHandle:
        goal = gripper_goal_t()
        goal.side, goal.gap, goal.max_effort, goal.timeout_s = side, gap, effort, timeout_s
        return self._moves.send_goal(goal, server_timeout=server_timeout)

    def move(self, side: str, gap: float, effort: float = 0.0, timeout_s: float = 0.0,
             server_timeout: float = 5.0) -> MoveOutcome:
        handle = self.start_move(side, gap, effort, timeout_s, server_timeout)
        handle.wait()
        return self.move_outcome(handle)

    def open(self, side: str, effort: float = 0.0) -> MoveOutcome:
        return self.move(side, MAX_GAP_M, effort)

    def close(self, side: str, effort: float = 0.0) -> MoveOutcome:
        """Closes fully: on an object this succeeds with holding and the object's width."""
        return self.move(side, 0.0, effort)

    @staticmethod
    def move_outcome(handle: ClientGoalHandle) -> MoveOutcome:
        result = handle.result
        return MoveOutcome(handle.status, handle.text, result.gap if result else float("nan"),
                           bool(result and result.holding))

    # -- events ----------------------------------------------------------------
    def start_wait(self, side: str, events: Iterable[str], thresholds: dict[str, float] | None = None,
                   timeout_s: float = 0.0, server_timeout: float = 5.0) -> ClientGoalHandle:
        """Starts waiting for the first of `events` ("contact", "bump", "slip"); cancel it to stop.

        thresholds: by kind, in N, m/s^2 and fraction; missing or 0 takes the service's default.
        timeout_s: sim seconds; 0 waits until cancelled.
        """
        events, thresholds = set(events), thresholds or {}
        unknown = (events | set(thresholds)) - set(EVENT_KINDS)
        if unknown:
            raise ValueError(f"unknown gripper event(s) {sorted(unknown)}; use {', '.join(EVENT_KINDS)}")
        goal = gripper_wait_goal_t()
        goal.side, goal.timeout_s = side, timeout_s
        goal.contact, goal.bump, goal.slip = CONTACT in events, BUMP in events, SLIP in events
        goal.contact_threshold = thresholds.get(CONTACT, 0.0)
        goal.bump_threshold = thresholds.get(BUMP, 0.0)
        goal.slip_threshold = thresholds.get(SLIP, 0.0)
        return self._waits.send_goal(goal, server_timeout=server_timeout)

    def wait_for(self, side: str, events: Iterable[str], thresholds: dict[str, float] | None = None,
                 timeout_s: float = 0.0, server_timeout: float = 5.0) -> EventOutcome:
        handle = self.start_wait(side, events, thresholds, timeout_s, server_timeout)
        handle.wait()
        return self.event_outcome(handle)

    @staticmethod
    def event_outcome(handle: ClientGoalHandle) -> EventOutcome:
        result = handle.result
        if result is None or not result.detected:
            return EventOutcome(handle.status, handle.text)
        event = result.event
        return EventOutcome(handle.status, handle.text, event.kind, event.magnitude, event.threshold,
                            event.finger, event.header.utime / 1e6)
