"""The learner process (`python -m learning`): where on a device each behavior succeeds.

Actions (rosco.channels.LEARN_ACTIONS): `learner/init` makes an action; `learner/classify` scans
the device and says where to act; `learner/report_result` judges a try from the sensors and
labels it; `learner/practice` trains an action by itself; `learner/status` lists the actions.
Everything it decides is in the home's SQLite store first (learning.store), so a learner killed
at any moment restarts where its last committed label left it.
"""
from __future__ import annotations

import argparse
import json
import math
import threading

from homes import site
from lcmtypes import (learn_action_status_t, learn_classify_goal_t, learn_classify_result_t, learn_feedback_t,
                      learn_init_goal_t, learn_init_result_t, learn_practice_goal_t, learn_practice_result_t,
                      learn_report_goal_t, learn_report_result_t, learn_status_goal_t, learn_status_result_t)
from learning.active import ActiveParams, Query
from learning.learner import Answer, CameraView, Learner
from learning.practice import Practice
from learning.sensing import FIXED_FRAME, Sensors
from learning.store import QUERIES, LearnerStore
from learning.verify import verifier
from rosco.actions import ActionServer, ServerGoalHandle
from rosco.channels import LEARN_CLASSIFY, LEARN_INIT, LEARN_PRACTICE, LEARN_REPORT, LEARN_STATUS, LEARNING_MODES
from rosco.errors import UserError
from rosco.frames import Transform
from rosco.process import ProcessContext

SIDES = ("left", "right")


def default_practice_poses(deployment: str, home: str) -> list[tuple[float, float, float]]:
    """Four poses around the deployment's parking pose (site.yaml), all facing as it does: the
    pose itself, 35 cm to either side and 40 cm back (the thesis used 4 per behavior)."""
    poses = site(home).robot_start.poses
    if deployment not in poses:
        raise UserError(f"home '{home}' has no parking pose named '{deployment}' in its site.yaml: give the "
                        f"practice poses (`rosco learn init ... --pose X,Y,YAW_DEG`, several times)")
    x, y, yaw = poses[deployment].xy_yaw
    ahead, left = (math.cos(yaw), math.sin(yaw)), (-math.sin(yaw), math.cos(yaw))
    return [(x, y, yaw), (x + 0.35 * left[0], y + 0.35 * left[1], yaw),
            (x - 0.35 * left[0], y - 0.35 * left[1], yaw), (x - 0.4 * ahead[0], y - 0.4 * ahead[1], yaw)]


class LearnerService:
    def __init__(self, ctx: ProcessContext, home: str, seed: int) -> None:
        self.ctx, self.home = ctx, home
        self.store = LearnerStore(home)
        self.params = ActiveParams()
        self.learner = Learner(self.store, self.params, seed)
        self.sensors = Sensors(ctx.bus, ctx.clock)
        self._answers: dict[int, Answer] = {}      # scan -> what classify answered on it
        self._practice: Practice | None = None
        self._lock = threading.Lock()
        self._servers = [
            ActionServer(ctx.bus, ctx.clock, LEARN_INIT, self._init, validate=self._check_init).start(),
            ActionServer(ctx.bus, ctx.clock, LEARN_CLASSIFY, self._classify, validate=self._check_classify).start(),
            ActionServer(ctx.bus, ctx.clock, LEARN_REPORT, self._report, validate=self._check_report).start(),
            ActionServer(ctx.bus, ctx.clock, LEARN_PRACTICE, self._practise, validate=self._check_practice).start(),
            ActionServer(ctx.bus, ctx.clock, LEARN_STATUS, self._status, policy="parallel").start(),
        ]

    def close(self) -> None:
        for server in self._servers:
            server.close()
        self.sensors.close()
        self.store.close()

    # -- validation: a goal the learner cannot act on is rejected with what to do ----------------
    def _known(self, action: str) -> str | None:
        names = [a.name for a in self.store.actions()]
        if action in names:
            return None
        return (f"no action '{action}' in home '{self.home}' (known: {', '.join(names) or 'none'}): "
                f"make it with `rosco learn init {action or 'NAME'} ...`")

    def _check_init(self, goal: learn_init_goal_t) -> str | None:
        try:
            verifier(goal.verification)
            if goal.verification_params:
                json.loads(goal.verification_params)
        except UserError as err:
            return str(err)
        except ValueError as err:
            return f"verification_params: not a JSON object ({err})"
        if goal.query not in ("", *QUERIES):
            return f"query must be one of {', '.join(QUERIES)}, not {goal.query!r}"
        if not all(map(math.isfinite, goal.seed)):
            return "seed: x, y, z must be finite numbers (metres, in the task frame)"
        return None

    def _check_classify(self, goal: learn_classify_goal_t) -> str | None:
        if goal.mode not in LEARNING_MODES or goal.side not in SIDES:
            return f"mode must be one of {', '.join(LEARNING_MODES)} and side one of {', '.join(SIDES)}"
        if goal.header.frame_id != FIXED_FRAME:
            return f"task_pose must be given in {FIXED_FRAME}, not '{goal.header.frame_id}'"
        return self._known(goal.action)

    def _check_report(self, goal: learn_report_goal_t) -> str | None:
        if goal.side not in SIDES or goal.source not in ("practice", "execution", "retry", "baseline"):
            return "side must be left or right, source practice, execution, retry or baseline"
        return self._known(goal.action)

    def _check_practice(self, goal: learn_practice_goal_t) -> str | None:
        if goal.max_labels < 0:
            return "max_labels must be 0 (until the stop rule) or more"
        return self._known(goal.action)

    # -- actions -----------------------------------------------------------------------------
    def _init(self, handle: ServerGoalHandle) -> learn_init_result_t:
        goal: learn_init_goal_t = handle.goal
        poses = [tuple(p) for p in goal.practice_poses] or default_practice_poses(goal.deployment, self.home)
        action = self.store.create_action(
            goal.action, deployment=goal.deployment, behavior=goal.behavior, verification=goal.verification,
            seed=goal.seed, verification_params=json.loads(goal.verification_params or "{}"),
            complement=goal.complement or None, query=goal.query or "active")
        for pose in poses:
            self.store.add_practice_pose(action.name, pose)
        result = learn_init_result_t()
        baseline = "random queries (the baseline), " if action.query == "random" else ""
        result.message = (f"action '{action.name}': {goal.behavior} at {action.deployment}, judged by "
                          f"{action.verification}, {baseline}{len(poses)} practice poses"
                          f"{f', complement {action.complement}' if action.complement else ''}")
        self.ctx.log.info(result.message)
        return result

    def _classify(self, handle: ServerGoalHandle) -> learn_classify_result_t:
        goal: learn_classify_goal_t = handle.goal
        task = Transform.from_xyz_quat(goal.task_pose.position, goal.task_pose.orientation)
        self._say(handle, goal.action, "scan", "looking at the device")
        scan = self.sensors.scan(hires=True, cancelled=handle.cancel_requested)
        if scan.hires is None or scan.hires_K is None or scan.hires_camera is None:
            raise UserError("perception/snapshot came without the 1280x960 image it was asked for")
        to_task = task.inverse()
        view = CameraView(to_task.apply(scan.cloud), scan.hires, scan.hires_K, to_task * scan.hires_camera,
                          {"hires.jpg": scan.hires_jpeg, "rgb.jpg": scan.rgb_jpeg})
        needs = verifier(self.store.action(goal.action).verification).needs
        before = self.sensors.snapshot(needs, goal.side, scan.rgb)
        stored = self.learner.add_scan(goal.action, view, before, stamp=scan.stamp)
        answer = (self.learner.query(stored) if goal.mode == "train" else self.learner.at_user_point(stored)
                  if goal.mode == "baseline" else self.learner.pick(stored, list(goal.failed)))
        with self._lock:
            self._answers[stored.id] = answer
            practice = self._practice
        if practice is not None and goal.mode == "train":
            practice.on_query(goal.action, Query(answer.index, answer.reason, max(answer.in_margin, 0)))
        result = learn_classify_result_t()
        result.found, result.reason, result.scan = answer.index is not None, answer.reason, stored.id
        result.labels = self.store.label_count(goal.action)
        result.in_margin, result.decision = answer.in_margin, answer.decision
        if answer.index is not None:
            in_task = stored.positions[answer.index]
            result.candidate = answer.index
            result.point_in_task = [float(v) for v in in_task]
            result.point = [float(v) for v in task.apply(in_task)]
        return result

    def _report(self, handle: ServerGoalHandle) -> learn_report_result_t:
        goal: learn_report_goal_t = handle.goal
        view = self.learner.view(goal.scan)
        needs = verifier(self.store.action(goal.action).verification).needs
        rgb = self.sensors.scan(hires=False, cancelled=handle.cancel_requested).rgb if "rgb" in needs else None
        after = self.sensors.snapshot(needs, goal.side, rgb)
        with self._lock:
            answer = self._answers.pop(goal.scan, None)
        result = learn_report_result_t()
        if goal.source == "baseline":
            verdict = self.learner.judge(view, goal.candidate, after)
            self.ctx.log.info("%s: baseline try %s (%s)", goal.action, "success" if verdict.success else "failure",
                              verdict.text)
            result.success, result.reading, result.text = verdict.success, verdict.reading, verdict.text
            return result
        source = "seed" if answer is not None and answer.seed_phase and goal.source == "practice" else goal.source
        outcome = self.learner.report(view, goal.candidate, after, source, goal.child_outcome,
                                      stamp=self.ctx.clock.now())
        self.ctx.log.info("%s: label %d %s (%s)", goal.action, outcome.label,
                          "success" if outcome.verdict.success else "failure", outcome.verdict.text)
        result.success, result.reading, result.text = outcome.verdict.success, outcome.verdict.reading, \
            outcome.verdict.text
        result.label, result.labels = outcome.label, outcome.successes + outcome.failures
        result.successes, result.failures, result.trained = outcome.successes, outcome.failures, outcome.trained
        return result

    def _practise(self, handle: ServerGoalHandle) -> learn_practice_result_t:
        goal: learn_practice_goal_t = handle.goal
        practice = Practice(self.ctx.bus, self.ctx.clock, self.learner, goal.action, goal.home or self.home,
                            goal.max_labels, handle.cancel_requested, handle.publish_feedback, self.params)
        with self._lock:
            self._practice = practice
        try:
            labels, reason = practice.run()
        finally:
            with self._lock:
                self._practice = None
            practice.close()
        result = learn_practice_result_t()
        result.labels, result.stop_reason = labels, reason
        result.successes, result.failures = self.learner.counts(goal.action)
        if handle.cancel_requested.is_set():
            handle.preempted(result, text=f"practice of {goal.action} stopped after {labels} labels")
        return result

    def _status(self, handle: ServerGoalHandle) -> learn_status_result_t:
        goal: learn_status_goal_t = handle.goal
        result = learn_status_result_t()
        result.home = self.home
        for action in self.store.actions():
            if goal.action and action.name != goal.action:
                continue
            entry = learn_action_status_t()
            entry.name, entry.deployment = action.name, action.deployment
            entry.complement, entry.verification = action.complement or "", action.verification
            entry.successes, entry.failures = self.learner.counts(action.name)
            entry.labels = entry.successes + entry.failures
            entry.scans = len(self.store.scans(action.name))
            record = self.store.classifier(action.name)
            entry.classifier_version = record.version if record is not None else 0
            stopped = self.store.stopped(action.name)
            entry.stop_reason = stopped.stop_reason if stopped is not None else ""
            result.actions.append(entry)
        result.n = len(result.actions)
        return result

    def _say(self, handle: ServerGoalHandle, action: str, phase: str, text: str) -> None:
        msg = learn_feedback_t()
        msg.action, msg.phase, msg.text, msg.in_margin = action, phase, text, -1
        handle.publish_feedback(msg)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m learning", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--home", default="default", help="whose learner database and deployments (default: default)")
    parser.add_argument("--seed", type=int, default=0, help="of the candidates' random draw (default: 0)")
    args = parser.parse_args(argv)
    ctx = ProcessContext("learner")
    service = LearnerService(ctx, args.home, args.seed)
    ctx.log.info("learner of home '%s' ready on %s (%s)", args.home, ctx.bus.url, service.store.path)
    try:
        ctx.spin()
    finally:
        service.close()
        ctx.close()
    return 0
