"""Practice (thesis 5.x): the robot trains an action by itself, from its practice poses in turn.

From each practice pose it runs the action's behavior in train mode: the behavior situates the
robot at the device, and its learning node tries where the learner asks and labels the try. At
most `labels_per_scan` tries follow one practice pose (one view); a view whose first query
finds nothing inside the margin ends at once. After every success the complementary action runs
(in execute mode, labelled too) until it succeeds, to put the device back; if it cannot,
practice stops rather than label tries on a device in the wrong state. The stop rule is fed with
each view's first query, as the thesis' per-pose convergence test was.

The learner drives the base and the executive as any client does, over their actions and the
executive's run protocol: it never imports them.
"""
from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from lcmtypes import executive_status_t, learn_feedback_t, navigate_goal_t, tuck_goal_t
from learning.active import ActiveParams, Query, StopRule
from learning.learner import Learner
from rosco.actions import ActionClient, ClientGoalHandle, GoalStatus
from rosco.bus import Bus
from rosco.channels import NAVIGATE, TUCK
from rosco.clock import Clock
from rosco.errors import UserError
from rosco.runs import COMMAND_CHANNEL, RunLost, StatusFollower, run_command, stop_command, wait_for_run

NAVIGATE_TIMEOUT_S = 180.0
TUCK_TIMEOUT_S = 60.0
COMPLEMENT_RUNS = 3           # the ROSCo version's retries of the reset
FAILED_RUNS_IN_A_ROW = 3      # behaviors that abort (not a verified failure) this often: stop, say why
EXECUTIVE_WAIT_S = 15.0


class PracticeError(UserError):
    """Practice cannot go on; the message says what to do."""


@dataclass
class View:
    """The tries after one visit of a practice pose."""

    pose: int                     # 1-based order
    first: Query | None = None    # the first query from here (the stop rule's input)
    labels: int = 0


class Practice:
    """One practice session of one action, run on the practice action's worker thread."""

    def __init__(self, bus: Bus, clock: Clock, learner: Learner, action: str, home: str, max_labels: int,
                 cancelled: threading.Event, feedback: Callable[[learn_feedback_t], None],
                 params: ActiveParams = ActiveParams()) -> None:
        self.bus, self.clock, self.learner, self.home = bus, clock, learner, home
        self.store = learner.store
        self.action = self.store.action(action)
        self.complement = self.store.action(self.action.complement) if self.action.complement else None
        self.max_labels, self.cancelled, self.feedback, self.params = max_labels, cancelled, feedback, params
        self.view: View | None = None
        self.stop = StopRule.of(params)
        self._navigate = ActionClient(bus, clock, NAVIGATE)
        self._tuck = ActionClient(bus, clock, TUCK)
        self._follower = StatusFollower(bus)

    def close(self) -> None:
        self._navigate.close()
        self._tuck.close()
        self._follower.close()

    # -- what the classify handler tells it -------------------------------------------------
    def on_query(self, action: str, query: Query) -> None:
        """The classify action's query for `action`: the first of a view feeds the stop rule."""
        if action == self.action.name and self.view is not None and self.view.first is None:
            self.view.first = query

    # -- the loop ---------------------------------------------------------------------------
    def run(self) -> tuple[int, str]:
        """Practises until the stop rule, max_labels or a cancel; (labels taken, stop reason or "")."""
        poses = self.store.practice_poses(self.action.name)
        if not poses:
            raise PracticeError(f"action '{self.action.name}' has no practice poses: give some with "
                                f"`rosco learn init ... --pose X,Y,YAW_DEG`")
        start = self.store.label_count(self.action.name)
        aborted_in_a_row = 0
        while True:                     # the practice poses in turn, until a return
            for pose in poses:
                self._say("navigate", f"to practice pose {pose.order}", pose.order)
                self._go_to(pose.pose)
                self.view = View(pose.order)
                while self.view.labels < self.params.labels_per_scan:
                    if self._done(start):
                        return self._taken(start), self.stop.reason
                    outcome, why = self._run(self.action.behavior, self.action.deployment, "train")
                    if self.view.labels == 0 and self.view.first is not None:
                        if self.stop.scan(self.view.first, self.store.label_count(self.action.name)):
                            self.store.record_history(self.action.name, stop_reason=self.stop.reason,
                                                      detail={"practice_pose": pose.order})
                            self._say("stopped", self.stop.reason, pose.order)
                            return self._taken(start), self.stop.reason
                    if outcome == "nothing_to_try":
                        break
                    if outcome not in ("succeeded", "failed"):
                        aborted_in_a_row += 1
                        if aborted_in_a_row >= FAILED_RUNS_IN_A_ROW:
                            raise PracticeError(
                                f"action '{self.action.name}': {self.action.behavior} ended {outcome} "
                                f"{aborted_in_a_row} times in a row ({why}): fix the behavior or the deployment, "
                                f"then practise again (the labels so far are kept)")
                        break    # situate again, from the next practice pose
                    aborted_in_a_row = 0
                    self.view.labels += 1
                    self._say("try", f"label {self.store.label_count(self.action.name)}: {outcome}", pose.order)
                    if outcome == "succeeded" and self.complement is not None:
                        self._reset(pose.order)

    def _done(self, start: int) -> bool:
        if self.cancelled.is_set():
            return True
        labels = self.store.label_count(self.action.name)
        if self.max_labels and labels - start >= self.max_labels:
            return True
        if labels >= self.params.label_budget:
            self.stop.reason = f"label budget reached ({labels} of {self.params.label_budget} labels)"
            self.store.record_history(self.action.name, stop_reason=self.stop.reason)
            return True
        return False

    def _taken(self, start: int) -> int:
        return self.store.label_count(self.action.name) - start

    def _reset(self, pose: int) -> None:
        """The complement until it succeeds, so that the next try of the action finds the device
        as the action expects it."""
        assert self.complement is not None
        for attempt in range(1, COMPLEMENT_RUNS + 1):
            self._say("complement", f"{self.complement.name}, run {attempt} of {COMPLEMENT_RUNS}", pose)
            outcome, why = self._run(self.complement.behavior, self.complement.deployment, "execute")
            if outcome == "succeeded" or self.cancelled.is_set():
                return
        raise PracticeError(f"the complement '{self.complement.name}' did not put the device back in "
                            f"{COMPLEMENT_RUNS} runs (last: {outcome}, {why}): reset the device by hand, "
                            f"then practise again")

    # -- the other processes ----------------------------------------------------------------
    def _go_to(self, pose: tuple[float, float, float]) -> None:
        """Tucks the arms (a run that aborted may have left one out: the base drives only tucked),
        then drives to the practice pose."""
        tuck = tuck_goal_t()
        tuck.tuck_left = tuck.tuck_right = True
        handle = self._await_goal(self._tuck, tuck, TUCK_TIMEOUT_S, "arm/tuck before driving on")
        if handle is None:
            return
        if handle.status is not GoalStatus.SUCCEEDED:
            raise PracticeError(f"arm/tuck before driving to the next practice pose ended {_ending(handle)}: "
                                f"see `rosco log arm`")
        x, y, yaw = pose
        goal = navigate_goal_t()
        goal.frame = "map"
        goal.pose.position = [x, y, 0.0]
        goal.pose.orientation = [0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)]
        handle = self._await_goal(self._navigate, goal, NAVIGATE_TIMEOUT_S,
                                  f"base/navigate to the practice pose ({x:.2f}, {y:.2f})")
        if handle is not None and handle.status is not GoalStatus.SUCCEEDED:
            raise PracticeError(f"base/navigate to the practice pose ({x:.2f}, {y:.2f}, "
                                f"{math.degrees(yaw):.0f} deg) ended {_ending(handle)}: move or remove that practice pose")

    def _await_goal(self, client: ActionClient, goal: object, timeout_s: float, what: str) -> ClientGoalHandle | None:
        """The goal's handle once it ended; None if practice was cancelled meanwhile (the goal is
        cancelled too); PracticeError if it outlasts `timeout_s`."""
        handle = client.send_goal(goal, server_timeout=10.0)
        deadline = self.clock.now() + timeout_s
        while not handle.wait(0.1):
            if self.cancelled.is_set() or self.clock.now() > deadline:
                handle.cancel()
                handle.wait(2.0)
                if self.cancelled.is_set():
                    return None
                raise PracticeError(f"{what} took longer than {timeout_s:g} s")
        return handle

    def _run(self, behavior: str, deployment: str, mode: str) -> tuple[str, str]:
        """Runs a behavior on the executive: (the learning node's outcome, or the run's; why)."""
        if not self.clock.wait_until(lambda: self._follower.latest is not None
                                     and self._follower.latest.state == "idle", EXECUTIVE_WAIT_S, stop=self.cancelled):
            if self.cancelled.is_set():
                return "preempted", "cancelled"
            raise PracticeError("the executive is not there or busy: see `rosco ps`; `rosco stop` a run in the way")
        cmd = run_command(str(Path(behavior).resolve()), deployment, self.home, learning_mode=mode)
        self.bus.publish(COMMAND_CHANNEL, cmd)
        try:
            final = wait_for_run(self._follower, cmd.run_id, self.cancelled)
        except RunLost as err:
            raise PracticeError(f"{err}: see `rosco ps` and the executive's log") from None
        if final is None:       # cancelled: stop the run and let its preemption reach the end
            self.bus.publish(COMMAND_CHANNEL, stop_command())
            try:
                wait_for_run(self._follower, cmd.run_id, threading.Event())
            except RunLost:
                pass
            return "preempted", "cancelled"
        return learning_outcome(final), final.reason

    def _say(self, phase: str, text: str, pose: int) -> None:
        successes, failures = self.learner.counts(self.action.name)
        msg = learn_feedback_t()
        msg.action, msg.phase, msg.text, msg.practice_pose = self.action.name, phase, text, pose
        msg.labels, msg.successes, msg.failures = successes + failures, successes, failures
        last = self.store.history(self.action.name, limit=1)
        msg.in_margin = last[0].margin if last and last[0].margin is not None else -1
        self.feedback(msg)


def _ending(handle: ClientGoalHandle) -> str:
    return f"{handle.status.name if handle.status else 'LOST'}{': ' + handle.text if handle.text else ''}"


def learning_outcome(status: executive_status_t) -> str:
    """The outcome of the run's (last) learning node, or the run's own if it never got there."""
    learned = [node for node in status.nodes if node.block == "learning" and node.status == "done"]
    return learned[-1].outcome if learned else status.last_outcome
