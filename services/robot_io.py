"""What every service reads from the robot: the latest joint states and the run-stop.

One listener each, so services agree on what "the arm is tucked" or "the run-stop is
engaged" means.
"""
from __future__ import annotations

import math
import threading
from typing import Callable

from lcmtypes import joint_state_t, run_stop_t
from pr2_description import ARM_JOINTS, TUCK_PRESETS
from rosco.bus import Bus
from rosco.clock import Clock

# docs/pr2.md §Tuck presets: the tuck action's classification thresholds (sum of |wrapped error|).
TUCKED_WITHIN_RAD = 0.1
UNTUCKED_WITHIN_RAD = 0.3


class JointStates:
    """The newest position, velocity and effort of every joint, by name."""

    def __init__(self, bus: Bus, clock: Clock) -> None:
        self.clock = clock
        self.position: dict[str, float] = {}
        self.velocity: dict[str, float] = {}
        self.effort: dict[str, float] = {}
        self.stamp = -1.0
        self._cond = threading.Condition()
        self._bus = bus
        self._sub = bus.subscribe("joint_states", joint_state_t, self._on_states)

    def close(self) -> None:
        self._bus.unsubscribe(self._sub)

    def _on_states(self, msg: joint_state_t) -> None:
        with self._cond:
            self.position = dict(zip(msg.name, msg.position))
            self.velocity = dict(zip(msg.name, msg.velocity))
            self.effort = dict(zip(msg.name, msg.effort))
            self.stamp = msg.header.utime / 1e6
            self._cond.notify_all()

    def wait_for_first(self, timeout_wall_s: float) -> bool:
        with self._cond:
            return self._cond.wait_for(lambda: self.stamp >= 0, timeout_wall_s)

    def positions(self, names: list[str]) -> list[float]:
        return [self.position[n] for n in names]


def fresh_joint_positions(bus: Bus, clock: Clock, timeout_wall_s: float) -> dict[str, float] | None:
    """One new joint-states message, for a process that needs the joints only now and then
    (the base checks the arms before it drives): it listens at 100 Hz only for that moment."""
    states = JointStates(bus, clock)
    try:
        return dict(states.position) if states.wait_for_first(timeout_wall_s) else None
    finally:
        states.close()


class RunStop:
    """Follows `run_stop`; services stop their motion and refuse goals while it is engaged."""

    def __init__(self, bus: Bus, on_engage: Callable[[], None] | None = None) -> None:
        self.engaged = False
        self._on_engage = on_engage
        bus.subscribe("run_stop", run_stop_t, self._on_msg)

    def _on_msg(self, msg: run_stop_t) -> None:
        was, self.engaged = self.engaged, bool(msg.engaged)
        if self.engaged and not was and self._on_engage is not None:
            self._on_engage()


def _wrapped(a: float) -> float:
    return abs(math.atan2(math.sin(a), math.cos(a)))


def arm_pose_error(positions: dict[str, float], side: str, preset: str) -> float:
    """Sum of |wrapped joint error| of one arm against a TUCK_PRESETS entry."""
    target = TUCK_PRESETS[preset]
    return sum(_wrapped(positions[name] - target[name]) for name in ARM_JOINTS[side])


def arm_state(positions: dict[str, float], side: str) -> str:
    """'tucked', 'untucked' or 'other', as the PR2 tuck action classifies an arm."""
    prefix = side[0]
    if arm_pose_error(positions, side, f"{prefix}_arm_tucked") < TUCKED_WITHIN_RAD:
        return "tucked"
    if arm_pose_error(positions, side, f"{prefix}_arm_untucked") < UNTUCKED_WITHIN_RAD:
        return "untucked"
    return "other"
