"""learning: a container around a behavior's manipulation states that acts where the learner says.

Thesis chapter 6: the learner picks a 3D point from a scan of the device (its active query in
`train` mode, the densest place of its predicted successes in `execute` mode), the task frame
becomes that point with the user's orientation, moved `offset` out along the surface normal
(the task frame's x), and the child runs there. The learner then judges the try from the robot's
sensors with the action's verification function and adds the label. A failed execution is
retried at the next best point, `retries` times. In `baseline` mode the child runs once at the
candidate nearest the user's point and the try is judged but adds no label: the experiments'
no-learning arm. The situating states stay outside, before it.
Inside the child, `task_frame` is the learned frame; after it, the deployment's again.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from lcmtypes import learn_classify_goal_t, learn_report_goal_t

from executive.blocks import Block, BlockContext, register
from executive.blocks._motion import SIDE, call
from executive.params import Param
from rosco.channels import LEARN_CLASSIFY, LEARN_REPORT, LEARNING_MODES
from rosco.frames import FrameError, Transform

FIXED_FRAME = "odom"          # the learned frame hangs from it: it stays put while the arm works
TASK_FRAME = "task_frame"
CLASSIFY_TIMEOUT_S = 120.0    # a scan with the 1280x960 camera, and the first action's PCA fit
REPORT_TIMEOUT_S = 60.0
VERIFICATIONS = ("light_switch", "rocker_switch", "drawer_pull", "drawer_push")   # learning.verify's


@register
class Learning(Block):
    name = "learning"
    doc = ("Container: asks the learner where to act on the device, runs its child with the task frame "
           "there, and has the learner judge the effect from the robot's sensors (train: label its query; "
           "execute: act at the best point, retry elsewhere after a failure). Outcome failed: no try worked; "
           "nothing_to_try: training from here is done.")
    container = True
    runs_child = True
    outcomes = ("failed", "nothing_to_try")
    params = (Param("action", "str", "the learner's name for this behavior at this device (`rosco learn init`)"),
              Param("mode", "choice", "train: try where the learner asks; execute: act where it predicts success; "
                    "baseline: act at the user's point, judged but not learned from", "execute",
                    choices=LEARNING_MODES),
              Param("verify", "choice", "how the effect is judged from the sensors (its thresholds: "
                    "`rosco learn status ACTION`)", "light_switch", choices=VERIFICATIONS),
              Param("complement", "str", "the action that undoes this one (switch off for switch on): practice "
                    "runs it after each success to reset the device", ""),
              Param("offset", "float", "the task frame's origin out from the learned point, along the surface "
                    "normal", 0.0, unit="cm", minimum=-10.0, maximum=20.0),
              SIDE,
              Param("retries", "int", "execute: tries at other points after a failure", 3, minimum=0, maximum=15))

    def run(self, ctx: BlockContext, params: dict[str, Any]) -> str:
        if ctx.run_child is None:
            return ctx.abort("the learning node has no child machine: put the manipulation states under 'machine'")
        mode = ctx.services.learning_mode or params["mode"]
        try:
            task = ctx.services.frames.lookup(FIXED_FRAME, TASK_FRAME)
        except FrameError as err:
            return ctx.abort(f"no task frame to learn in ({err}): run on a deployment, or situate first")
        bound = ctx.services.named_frame(TASK_FRAME)
        failed: list[int] = []
        tries = 1 + params["retries"] if mode == "execute" else 1
        for attempt in range(1, tries + 1):
            outcome, query = call(ctx, LEARN_CLASSIFY, _classify_goal(params, mode, task, failed),
                                  timeout=CLASSIFY_TIMEOUT_S)
            if outcome != "succeeded":
                return outcome if outcome != "timed_out" else "aborted"
            if not query.found:
                ctx.report(f"{params['action']}: nothing to try ({query.reason})")
                return "nothing_to_try" if mode == "train" else ctx.abort(
                    f"the learner has no point to act at: {query.reason}")
            x, y, z = (100.0 * v for v in query.point_in_task)
            ctx.report(f"try {attempt}: {query.reason} at ({x:.1f}, {y:.1f}, {z:.1f}) cm in the task frame"
                       f"{f', f = {query.decision:+.2f}' if query.decision else ''}")
            normal = task.rotation.apply([1.0, 0.0, 0.0])
            ctx.services.set_frame(TASK_FRAME, FIXED_FRAME,
                                   Transform(np.asarray(query.point) + params["offset"] * normal, task.rotation))
            try:
                child_outcome = ctx.run_child()
            finally:
                if bound is not None:
                    ctx.services.set_frame(TASK_FRAME, *bound)
            if child_outcome == "preempted" or ctx.cancelled.is_set():
                return "preempted"      # an interrupted try is no evidence: no label
            outcome, verdict = call(ctx, LEARN_REPORT, _report_goal(params, mode, query, attempt, child_outcome),
                                    timeout=REPORT_TIMEOUT_S)
            if outcome != "succeeded":
                return outcome if outcome != "timed_out" else "aborted"
            ctx.report(f"baseline try: {verdict.text}" if mode == "baseline" else
                       f"label {verdict.label}: {verdict.text} ({verdict.successes} successes, "
                       f"{verdict.failures} failures)")
            if verdict.success:
                return "succeeded"
            failed.append(verdict.label)
        return "failed"


def _classify_goal(params: dict[str, Any], mode: str, task: Transform, failed: list[int]) -> learn_classify_goal_t:
    goal = learn_classify_goal_t()
    goal.action, goal.mode, goal.side = params["action"], mode, params["side"]
    goal.header.frame_id = FIXED_FRAME
    goal.task_pose.position = [float(v) for v in task.translation]
    goal.task_pose.orientation = [float(v) for v in task.quat]
    goal.failed, goal.n_failed = list(failed), len(failed)
    return goal


def _report_goal(params: dict[str, Any], mode: str, query: Any, attempt: int,
                 child_outcome: str) -> learn_report_goal_t:
    goal = learn_report_goal_t()
    goal.action, goal.scan, goal.candidate, goal.side = params["action"], query.scan, query.candidate, params["side"]
    goal.source = {"train": "practice", "baseline": "baseline"}.get(mode, "execution" if attempt == 1 else "retry")
    goal.child_outcome = child_outcome
    return goal
