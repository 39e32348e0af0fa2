"""What every moving goal shares: one owner per joint, commands out, and why a motion stops.

A goal claims the joints it moves. Claiming joints another goal holds takes them over: that
goal stops commanding at once and ends PREEMPTED, saying who took over. Each control period
a motion checks, in this order, the run-stop (abort: the bridge already holds every joint),
its cancel (hold where the arm is, preempted), a takeover, and fresh joint states.
"""
from __future__ import annotations

import threading
import time
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from rosco.clock import Rate
from rosco.frames import FrameError, Transform

if TYPE_CHECKING:
    from rosco.actions import ServerGoalHandle

COMMAND_HZ = 100.0
FEEDBACK_PERIOD_S = 0.1
# Joint states are stale when none came for this long in wall time *and* the sim clock has
# moved on this far past the newest: a loaded machine stalls processes for a moment, and
# after a stall the clock may be heard before the joint states queued behind it.
JOINT_STATES_TIMEOUT_S = 1.0
TAKEOVER_WAIT_S = 1.0          # wall: how long a new goal waits for the old owner to let go
RUN_STOP_TEXT = "run-stop engaged"


class Interrupted(Exception):
    """The motion must end now; `kind` is cancel, run_stop, takeover or stale."""

    def __init__(self, kind: str, text: str) -> None:
        super().__init__(text)
        self.kind = kind


class GoalFailed(Exception):
    """The goal cannot go on (stuck, unreachable, in collision); the arm holds where it is."""

    def __init__(self, text: str, result: Any = None) -> None:
        super().__init__(text)
        self.result = result


class Claim:
    """A goal's hold on a set of joints."""

    def __init__(self, label: str, joints: set[str]) -> None:
        self.label, self.joints = label, joints
        self.taken_by: str | None = None
        self.released = threading.Event()


class JointArbiter:
    """One owner per joint across every action of the service."""

    def __init__(self) -> None:
        self._owners: dict[str, Claim] = {}
        self._table = threading.Lock()
        self._claiming = threading.Lock()   # one claimant at a time: take over, wait, register

    def claim(self, label: str, joints: set[str]) -> Claim:
        claim = Claim(label, joints)
        with self._claiming:
            with self._table:
                others = {self._owners[j] for j in joints if j in self._owners}
                for other in others:
                    other.taken_by = label
            deadline = time.monotonic() + TAKEOVER_WAIT_S
            for other in others:
                other.released.wait(max(0.0, deadline - time.monotonic()))
            with self._table:
                for joint in joints:
                    self._owners[joint] = claim
        return claim

    def release(self, claim: Claim) -> None:
        with self._table:
            for joint in claim.joints:
                if self._owners.get(joint) is claim:
                    del self._owners[joint]
        claim.released.set()


class MotionRobot(Protocol):
    """What a motion needs of the robot (services.arm.robot.ArmRobot is the one there is)."""

    arbiter: JointArbiter
    clock: Any
    joints: Any
    run_stop: Any

    def publish_command(self, names: list[str], positions: np.ndarray, velocities: np.ndarray,
                        max_effort: float) -> None: ...

    def base_from(self, frame: str) -> Transform: ...


class Motion:
    """One goal moving `joints`: claims them, commands them, and checks whether to stop."""

    def __init__(self, robot: "MotionRobot", handle: "ServerGoalHandle", joints: list[str],
                 label: str) -> None:
        self.robot, self.handle, self.label = robot, handle, label
        self.joints = list(joints)
        self.claim = robot.arbiter.claim(label, set(joints))
        self.started = robot.clock.now()
        self._last_feedback = -1e9
        self._stamp, self._stamp_at = robot.joints.stamp, time.monotonic()
        self._frames: dict[str, Transform] = {}

    def close(self) -> None:
        self.robot.arbiter.release(self.claim)

    def elapsed(self) -> float:
        return self.robot.clock.now() - self.started

    def check(self) -> None:
        """Raises Interrupted when the motion has to end now."""
        robot = self.robot
        if robot.run_stop.engaged:
            raise Interrupted("run_stop", RUN_STOP_TEXT)
        if self.handle.cancel_requested.is_set():
            raise Interrupted("cancel", "cancelled: holding where the arm is")
        if self.claim.taken_by is not None:
            raise Interrupted("takeover", f"'{self.claim.taken_by}' took over the joints")
        now = time.monotonic()
        if robot.joints.stamp != self._stamp:
            self._stamp, self._stamp_at = robot.joints.stamp, now
        elif (now - self._stamp_at > JOINT_STATES_TIMEOUT_S
              and robot.clock.now() - robot.joints.stamp > JOINT_STATES_TIMEOUT_S):
            raise Interrupted("stale", f"no new joint states for {now - self._stamp_at:.1f} s "
                                       f"(is sim_bridge running?)")

    def sleep(self, rate: Rate) -> None:
        """Until the next period; a cancel wakes it at once."""
        rate.sleep(self.handle.cancel_requested)

    def command(self, names: list[str], positions: np.ndarray, velocities: np.ndarray | None = None,
                max_effort: float = 0.0) -> None:
        """Position targets with velocity feed-forward; max_effort (N m) caps every joint, 0: its limit."""
        velocities = np.zeros(len(names)) if velocities is None else velocities
        self.robot.publish_command(names, positions, velocities, max_effort)

    def hold(self) -> None:
        """Stops the joints where they will be when the command lands (measured + v * age)."""
        states = self.robot.joints
        position, velocity, stamp = states.position, states.velocity, states.stamp
        age = max(0.0, self.robot.clock.now() - stamp)
        self.command(self.joints, np.array([position[n] + velocity[n] * age for n in self.joints]))

    def base_from(self, frame: str) -> Transform:
        """robot.base_from (which waits a little for a stale frame), and past the first
        lookup, a frame gone stale keeps its last value for the rest of the motion (as a
        named frame keeps its last known pose)."""
        try:
            value = self.robot.base_from(frame)
        except FrameError:
            if frame in self._frames:
                return self._frames[frame]
            raise
        self._frames[frame] = value
        return value

    def feedback_due(self) -> bool:
        now = self.robot.clock.now()
        if now - self._last_feedback >= FEEDBACK_PERIOD_S:
            self._last_feedback = now
            return True
        return False
