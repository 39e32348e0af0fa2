"""The gripper service: both grippers' motions, and events from their sensors.

Actions `gripper` (go to a gap with a maximum effort; closing on an object succeeds with
`holding`) and `gripper/wait_for_event` (ends at the first chosen event), an event stream on
`gripper/events` at the service's thresholds, and the detectors' signal levels on
`gripper/<side>/signals`. Everything it knows of the hardware comes over LCM; it also listens to
the arm's `joint_command` stream and the joint states, so that the bump detector knows which
accelerations the arm's own motion causes (services/gripper/own_motion.py).
"""
from __future__ import annotations

import math
import threading
from typing import Callable

import numpy as np

from lcmtypes import (
    accelerometer_t,
    gripper_command_t,
    gripper_event_t,
    gripper_feedback_t,
    gripper_goal_t,
    gripper_result_t,
    gripper_signals_t,
    gripper_state_t,
    gripper_wait_goal_t,
    gripper_wait_result_t,
    joint_command_t,
    joint_state_t,
    tactile_t,
)
from pr2_description import FINGER_JOINTS, SIDES, joint_limits
from rosco.actions import ActionServer, ServerGoalHandle
from rosco.channels import GRIPPER, GRIPPER_WAIT_FOR_EVENT
from rosco.process import ProcessContext
from services.gripper.detect import (
    BUMP,
    CONTACT,
    EVENT_KINDS,
    HOLD_MIN_N,
    SLIP,
    BumpDetector,
    EdgeTrigger,
    Reading,
    TactileDetector,
    TactileReadings,
    Thresholds,
)
from services.gripper.own_motion import CommandedMotion
from services.robot_io import RunStop

EVENTS_CHANNEL = "gripper/events"
DEFAULT_EFFORT_N = 50.0
# The fingers' figures come from the URDF: each finger travels 0..upper at up to `velocity`.
_FINGER = joint_limits()[FINGER_JOINTS["right"][0]]
MAX_GAP_M = 2 * _FINGER.upper
MAX_EFFORT_N = _FINGER.effort
GAP_SPEED_MPS = 2 * _FINGER.velocity   # the setpoint moves this fast: objects are squeezed, not hit
CONTROL_HZ = 50.0
FEEDBACK_PERIOD_S = 0.1
GAP_TOLERANCE_M = 0.003
STALL_SETTLE_S = 0.25      # a "stalled" older than the new setpoint's first effect is stale
TIMEOUT_MARGIN_S = 1.0
FIRST_STATE_WAIT_S = 2.0
MAX_TICK_S = 0.1           # a longer pause of this process does not count against the fingers
SENSOR_QUEUE = 1000        # messages kept per sensor channel: the detectors need every sample
SILENT_SENSORS_S = 1.0     # a wait's deadline passes on the clock alone this long after it


class GripperSide:
    """One gripper as the service sees it: latest state, detectors, listeners, one owner."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.state: gripper_state_t | None = None
        self.tactile = TactileDetector()
        self.bump = BumpDetector()
        self.last_tactile: TactileReadings | None = None
        self.bump_peak = 0.0
        self.opening = False   # a goal is opening it: the grip force going away is no slip
        self._listeners: list[Callable[[Reading], None]] = []
        self._listeners_lock = threading.Lock()
        self._motion = threading.Lock()
        self._owner: threading.Event | None = None
        self._owner_lock = threading.Lock()

    # -- readings out to waiting goals -----------------------------------------
    def add_listener(self, listener: Callable[[Reading], None]) -> None:
        with self._listeners_lock:
            self._listeners.append(listener)

    def remove_listener(self, listener: Callable[[Reading], None]) -> None:
        with self._listeners_lock:
            self._listeners.remove(listener)

    def notify(self, reading: Reading) -> None:
        with self._listeners_lock:
            listeners = list(self._listeners)
        for listener in listeners:
            listener(reading)

    # -- one motion goal at a time --------------------------------------------
    def claim(self) -> threading.Event:
        """Asks the running motion goal to end and waits for it; the event says "you were replaced"."""
        mine = threading.Event()
        with self._owner_lock:
            if self._owner is not None:
                self._owner.set()
            self._owner = mine
        self._motion.acquire()
        return mine

    def release(self, mine: threading.Event) -> None:
        with self._owner_lock:
            if self._owner is mine:
                self._owner = None
        self._motion.release()

    @property
    def holding(self) -> bool:
        """Stalled on something, or both fingertips pressed."""
        state, tactile = self.state, self.last_tactile
        loaded = tactile is not None and tactile.baseline_ready and min(tactile.contact_force) >= HOLD_MIN_N
        return bool(state is not None and state.stalled) or loaded


class GripperService:
    """Serves both grippers; `thresholds` are the event stream's and the waits' defaults."""

    def __init__(self, ctx: ProcessContext, thresholds: Thresholds = Thresholds()) -> None:
        self.ctx, self.thresholds = ctx, thresholds
        self.sides = {side: GripperSide(side) for side in SIDES}
        self.run_stop = RunStop(ctx.bus)
        self._triggers = {side: {kind: EdgeTrigger(kind, thresholds.of(kind)) for kind in EVENT_KINDS}
                          for side in SIDES}
        for side in SIDES:
            for part, msg_type, handler in (("state", gripper_state_t, self._on_state),
                                            ("tactile", tactile_t, self._on_tactile),
                                            ("accel", accelerometer_t, self._on_accel)):
                ctx.bus.subscribe(f"gripper/{side}/{part}", msg_type, handler, queue_capacity=SENSOR_QUEUE)
        self.own_motion = CommandedMotion()
        ctx.bus.subscribe("joint_command", joint_command_t, self._on_joint_command, queue_capacity=SENSOR_QUEUE)
        ctx.bus.subscribe("joint_states", joint_state_t,
                          lambda msg: self.own_motion.on_joint_states(list(msg.name), list(msg.position)))
        self._servers: list[ActionServer] = []

    def start(self) -> "GripperService":
        clock, bus = self.ctx.clock, self.ctx.bus
        self._servers = [
            ActionServer(bus, clock, GRIPPER, self._execute_move, validate=self._validate_move,
                         policy="parallel").start(),
            ActionServer(bus, clock, GRIPPER_WAIT_FOR_EVENT, self._execute_wait, validate=_validate_wait,
                         policy="parallel").start(),
        ]
        return self

    def close(self) -> None:
        for server in self._servers:
            server.close()

    # -- sensors in (on the bus thread) ----------------------------------------
    def _on_state(self, msg: gripper_state_t) -> None:
        side = self.sides.get(msg.side)
        if side is not None and math.isfinite(msg.gap):
            side.state = msg

    def _on_tactile(self, msg: tactile_t) -> None:
        side = self.sides.get(msg.side)
        cells = np.array([msg.left_finger, msg.right_finger], dtype=float)
        if side is None or not np.all(np.isfinite(cells)):
            return
        if side.last_tactile is not None and msg.header.utime / 1e6 <= side.last_tactile.stamp:
            return      # stale or repeated (a stray zero sample would pull the baseline down for good)
        stalled = side.state is not None and side.state.stalled
        readings = side.tactile.update(msg.header.utime / 1e6, cells, stalled, releasing=side.opening)
        side.last_tactile = readings
        for reading in readings.readings:
            self._dispatch(side, reading)
        self._publish_signals(side, readings)

    def _on_accel(self, msg: accelerometer_t) -> None:
        """A batch of samples, oldest first; the newest one is at header.utime."""
        side = self.sides.get(msg.side)
        samples = np.array(msg.samples, dtype=float).reshape(-1, 3)
        if side is None or len(samples) != msg.n or not np.all(np.isfinite(samples)) \
                or not (math.isfinite(msg.sample_period_s) and msg.sample_period_s >= 0):
            return
        newest = msg.header.utime / 1e6
        for age, acceleration in zip(range(len(samples) - 1, -1, -1), samples):
            stamp = newest - age * msg.sample_period_s
            reading = side.bump.update(stamp, acceleration - self.own_motion.predicted(side.name, stamp))
            side.bump_peak = max(side.bump_peak, reading.magnitude)
            self._dispatch(side, reading)

    def _on_joint_command(self, msg: joint_command_t) -> None:
        self.own_motion.on_command(msg.header.utime / 1e6, list(msg.name), list(msg.position), list(msg.velocity))

    def _dispatch(self, side: GripperSide, reading: Reading) -> None:
        side.notify(reading)
        trigger = self._triggers[side.name][reading.kind]
        if trigger.update(reading):
            self.ctx.bus.publish(EVENTS_CHANNEL, event_msg(side.name, reading, trigger.threshold))

    def _publish_signals(self, side: GripperSide, readings: TactileReadings) -> None:
        msg = gripper_signals_t()
        msg.header.utime = int(readings.stamp * 1e6)
        msg.side, msg.baseline_ready = side.name, readings.baseline_ready
        msg.contact_force = list(readings.contact_force)
        msg.bump, side.bump_peak = side.bump_peak, 0.0
        msg.slip, msg.holding = readings.slip, readings.holding
        self.ctx.bus.publish(f"gripper/{side.name}/signals", msg)

    # -- action `gripper` -------------------------------------------------------
    def _validate_move(self, goal: gripper_goal_t) -> str | None:
        if goal.side not in SIDES:
            return f"side must be 'left' or 'right', got {goal.side!r}"
        if not (math.isfinite(goal.gap) and 0.0 <= goal.gap <= MAX_GAP_M + 1e-9):
            return f"gap must be between 0 and {MAX_GAP_M * 100:g} cm, got {goal.gap * 100:g} cm"
        if not (math.isfinite(goal.max_effort) and 0.0 <= goal.max_effort <= MAX_EFFORT_N):
            return f"max_effort must be between 0 (default {DEFAULT_EFFORT_N:g} N) and {MAX_EFFORT_N:g} N, " \
                   f"got {goal.max_effort:g} N"
        if not (math.isfinite(goal.timeout_s) and goal.timeout_s >= 0.0):
            return f"timeout_s must be >= 0 (0: from the travel), got {goal.timeout_s:g}"
        if self.run_stop.engaged:
            return "the run-stop is engaged: release it before moving the gripper"
        return None

    def _execute_move(self, handle: ServerGoalHandle) -> gripper_result_t | None:
        side = self.sides[handle.goal.side]
        replaced = side.claim()
        try:
            return self._move(handle, side, replaced)
        finally:
            side.opening = False
            side.release(replaced)

    def _move(self, handle: ServerGoalHandle, side: GripperSide, replaced: threading.Event) -> gripper_result_t | None:
        goal: gripper_goal_t = handle.goal
        clock, name = self.ctx.clock, side.name
        effort = goal.max_effort or DEFAULT_EFFORT_N
        if not clock.wait_until(lambda: side.state is not None, FIRST_STATE_WAIT_S, stop=handle.cancel_requested):
            handle.abort(text=f"no state from the {name} gripper: is the robot (sim_bridge) running?")
            return None
        start, start_gap = clock.now(), side.state.gap
        closing = goal.gap < start_gap
        side.opening = not closing
        timeout = goal.timeout_s or abs(goal.gap - start_gap) / GAP_SPEED_MPS + TIMEOUT_MARGIN_S
        setpoint, last_tick, last_feedback, elapsed = start_gap, start, -math.inf, 0.0
        rate = clock.rate(CONTROL_HZ)
        while True:
            now, state = clock.now(), side.state
            if self.run_stop.engaged:
                handle.abort(self._result(side), f"run-stop engaged: the {name} gripper stopped at "
                                                 f"{state.gap * 100:.1f} cm")
                return None
            if handle.cancel_requested.is_set():
                # The setpoint, not the last measured gap: the fingers are there or on the way
                # (a measurement is a few ms old; holding it would move them back).
                self._command(name, setpoint, effort)
                handle.preempted(self._result(side), f"cancelled: the {name} gripper holds {setpoint * 100:.1f} cm")
                return None
            if replaced.is_set():
                handle.preempted(self._result(side), f"replaced by a newer goal for the {name} gripper")
                return None
            tick, last_tick = min(now - last_tick, MAX_TICK_S), now
            elapsed += tick
            setpoint = _toward(setpoint, goal.gap, GAP_SPEED_MPS * tick)
            self._command(name, setpoint, effort)
            settled = state.header.utime / 1e6 >= start + STALL_SETTLE_S
            if setpoint == goal.gap and abs(state.gap - goal.gap) <= GAP_TOLERANCE_M:
                return self._result(side)
            if settled and state.stalled:
                if closing:
                    self._command(name, goal.gap, effort)  # keep squeezing with the full effort
                    return self._result(side)
                self._command(name, state.gap, effort)
                handle.abort(self._result(side), f"the {name} gripper is blocked at {state.gap * 100:.1f} cm "
                                                 f"while opening to {goal.gap * 100:.1f} cm")
                return None
            if elapsed > timeout:
                self._command(name, state.gap, effort)
                handle.abort(self._result(side), f"the {name} gripper did not reach {goal.gap * 100:.1f} cm "
                                                 f"within {timeout:.1f} s: it is at {state.gap * 100:.1f} cm "
                                                 f"and not stalled")
                return None
            if now - last_feedback >= FEEDBACK_PERIOD_S:
                last_feedback = now
                handle.publish_feedback(_feedback(state, setpoint))
            rate.sleep(handle.cancel_requested)

    def _command(self, side: str, gap: float, effort: float) -> None:
        msg = gripper_command_t()
        msg.header.utime = self.ctx.clock.now_utime()
        msg.side, msg.gap, msg.max_effort = side, gap, effort
        self.ctx.bus.publish("gripper/command", msg)

    @staticmethod
    def _result(side: GripperSide) -> gripper_result_t:
        result = gripper_result_t()
        state = side.state
        result.gap, result.effort, result.stalled = state.gap, state.effort, state.stalled
        result.holding = side.holding
        return result

    # -- action `gripper/wait_for_event` ---------------------------------------
    def _execute_wait(self, handle: ServerGoalHandle) -> gripper_wait_result_t | None:
        goal: gripper_wait_goal_t = handle.goal
        side, clock = self.sides[goal.side], self.ctx.clock
        thresholds = self.thresholds.overridden(goal.contact_threshold, goal.bump_threshold, goal.slip_threshold)
        kinds = [kind for kind, wanted in ((CONTACT, goal.contact), (BUMP, goal.bump), (SLIP, goal.slip))
                 if wanted]
        start = clock.now()
        deadline = start + goal.timeout_s if goal.timeout_s > 0 else math.inf
        found: list[Reading] = []
        newest = [start]             # stamp of the newest sample seen: the timeout is judged on data
        detected = threading.Event()

        def listen(reading: Reading) -> None:
            if reading.kind not in kinds or detected.is_set() or reading.stamp < start:
                return
            newest[0] = max(newest[0], reading.stamp)
            if reading.magnitude >= thresholds.of(reading.kind) and reading.stamp <= deadline:
                found.append(reading)
                detected.set()

        def over() -> bool:
            return detected.is_set() or newest[0] >= deadline or clock.now() >= deadline + SILENT_SENSORS_S

        side.add_listener(listen)
        try:
            clock.wait_until(over, math.inf, poll=0.005, stop=handle.cancel_requested)
        finally:
            side.remove_listener(listen)
        result = gripper_wait_result_t()
        if detected.is_set():
            reading = found[0]
            result.detected, result.event = True, event_msg(side.name, reading, thresholds.of(reading.kind))
            result.waited_s = reading.stamp - start
            return result
        result.waited_s = clock.now() - start
        if handle.cancel_requested.is_set():
            handle.preempted(result, "cancelled before any event")
            return None
        levels = ", ".join(f"{kind} {thresholds.of(kind):g} {_UNITS[kind]}" for kind in kinds)
        silent = "" if newest[0] >= deadline else " (its sensors fell silent)"
        handle.abort(result, f"timed out after {goal.timeout_s:g} s: no event on the {side.name} gripper "
                             f"({levels}){silent}")
        return None


_UNITS = {CONTACT: "N", BUMP: "m/s^2", SLIP: "(fraction)"}


def _validate_wait(goal: gripper_wait_goal_t) -> str | None:
    if goal.side not in SIDES:
        return f"side must be 'left' or 'right', got {goal.side!r}"
    if not (goal.contact or goal.bump or goal.slip):
        return "choose at least one event to wait for: contact, bump or slip"
    for field in ("contact_threshold", "bump_threshold", "slip_threshold", "timeout_s"):
        value = getattr(goal, field)
        if not (math.isfinite(value) and value >= 0.0):
            return f"{field} must be >= 0 (0: the default), got {value:g}"
    return None


def event_msg(side: str, reading: Reading, threshold: float) -> gripper_event_t:
    msg = gripper_event_t()
    msg.header.utime = int(round(reading.stamp * 1e6))
    msg.side, msg.kind, msg.magnitude = side, reading.kind, reading.magnitude
    msg.threshold, msg.finger = threshold, reading.finger
    return msg


def _feedback(state: gripper_state_t, setpoint: float) -> gripper_feedback_t:
    feedback = gripper_feedback_t()
    feedback.gap, feedback.setpoint = state.gap, setpoint
    feedback.effort, feedback.stalled = state.effort, state.stalled
    return feedback


def _toward(value: float, target: float, step: float) -> float:
    if abs(target - value) <= step:
        return target
    return value + math.copysign(step, target - value)
