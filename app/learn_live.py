"""`rosco learn init|practice|run`: the commands that talk to the running learner and executive.

init reads the behavior's `learning` nodes (their action, verification and complement are the
behavior's, as its author wrote them) and makes each action in the learner; practice lets the
robot train an action by itself, with a progress bar, and Ctrl-C stops it with every label so far
kept; run executes an action's behavior where the learner predicts success.
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from lcmtypes import learn_feedback_t, learn_init_goal_t, learn_practice_goal_t
from rosco.actions import ActionClient, GoalStatus
from rosco.bus import Bus
from rosco.channels import LEARN_INIT, LEARN_PRACTICE
from rosco.clock import Clock
from learning.store import QUERIES, check_action, open_store
from rosco.errors import UserError

LEARNER_WAIT_S = 15.0
LEARNER_LOST_S = 3.0         # silent this long: the learner is gone
INIT_TIMEOUT_S = 30.0
CANCEL_WAIT_S = 600.0       # a try under way ends (and is labelled) before practice stops


def live_commands(commands: argparse._SubParsersAction) -> None:
    init = commands.add_parser("init", help="make the learning actions of a behavior's learning nodes")
    init.add_argument("behavior", type=Path, metavar="BEHAVIOR.yaml", help="a behavior with a learning node")
    init.add_argument("--deployment", required=True, help="where it acts, e.g. living_light")
    init.add_argument("--seed", type=_xyz_cm, default=(0.0, 0.0, 0.0), metavar="X,Y,Z",
                      help="your rough point in the task frame, in cm (default: its origin)")
    init.add_argument("--pose", type=_pose, action="append", default=[], metavar="X,Y,YAW_DEG",
                      help="a practice pose on the map (m, m, deg), once each (default: 4 around the "
                           "deployment's parking pose)")
    init.add_argument("--query", choices=QUERIES, default="active",
                      help="how practice picks its tries: active (at the boundary) or random (the baseline)")
    init.add_argument("--home", default="default", help="the home (default: default)")
    init.set_defaults(func=run_init)

    practice = commands.add_parser("practice", help="the robot trains an action by itself (Ctrl-C stops it)")
    practice.add_argument("action", metavar="ACTION")
    practice.add_argument("--labels", type=int, default=0, metavar="N",
                          help="stop after N more labels (default: when the stop rule fires)")
    practice.add_argument("--home", default="default", help="the home (default: default)")
    practice.set_defaults(func=run_practice)

    run = commands.add_parser("run", help="run an action's behavior where the learner predicts success")
    run.add_argument("action", metavar="ACTION")
    run.add_argument("--mode", choices=("execute", "baseline"), default="execute",
                     help="execute: where it predicts success, retrying elsewhere; baseline: once at your "
                          "rough point, judged but not learned from (what it did before learning)")
    run.add_argument("--home", default="default", help="the home (default: default)")
    run.set_defaults(func=run_action)


def _xyz_cm(text: str) -> tuple[float, float, float]:
    try:
        x, y, z = (float(v) / 100.0 for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: give x,y,z in cm, e.g. 0,1.5,-2") from None
    if not all(map(math.isfinite, (x, y, z))):
        raise argparse.ArgumentTypeError(f"{text!r}: x, y and z must be finite")
    return x, y, z


def _pose(text: str) -> tuple[float, float, float]:
    try:
        x, y, yaw = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: give x,y,yaw_deg on the map, e.g. 2.5,2.0,0") from None
    if not all(map(math.isfinite, (x, y, yaw))):
        raise argparse.ArgumentTypeError(f"{text!r}: x, y and yaw must be finite")
    return x, y, math.radians(yaw)


def learning_nodes(path: Path) -> list[dict[str, Any]]:
    """The parameters of every learning node of a behavior file (checked as `rosco validate` does)."""
    from executive.behavior import load_behavior

    found = [state.params for _, state in load_behavior(path).walk() if state.block.name == "learning"]
    if not found:
        raise UserError(f"{path}: no learning node: put the behavior's manipulation states in a `learning` "
                        f"container (see docs/learning.md)")
    return found


def _client(bus: Bus, clock: Clock, spec) -> ActionClient:
    # A learner fitting its PCA basis on a loaded 2-core host went 0.75 s without a heartbeat
    # (2026-12-20, a second simulator running): practice was declared lost mid-session.
    client = ActionClient(bus, clock, spec, lost_timeout=LEARNER_LOST_S)
    if not client.wait_for_server(LEARNER_WAIT_S):
        raise UserError(f"no learner answered on {bus.url} within {LEARNER_WAIT_S:g} s: start the set "
                        f"(`rosco launch default`)")
    return client


def run_init(args: argparse.Namespace) -> int:
    path = args.behavior.resolve()
    nodes = learning_nodes(path)
    with Bus("rosco-learn") as bus:
        client = _client(bus, Clock(bus), LEARN_INIT)
        for params in nodes:
            goal = learn_init_goal_t()
            goal.action, goal.deployment, goal.behavior = params["action"], args.deployment, str(path)
            goal.complement, goal.verification = params["complement"], params["verify"]
            goal.verification_params, goal.seed, goal.query = "", list(args.seed), args.query
            goal.practice_poses, goal.n_poses = [list(p) for p in args.pose], len(args.pose)
            handle = client.call(goal, timeout=INIT_TIMEOUT_S)
            if handle.status is not GoalStatus.SUCCEEDED:
                raise UserError(f"learner/init of '{goal.action}': {handle.text or handle.status}")
            print(handle.result.message)
    return 0


def run_practice(args: argparse.Namespace) -> int:
    from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn,
                               TimeRemainingColumn)

    if args.labels < 0:
        raise UserError("--labels must be 0 (until the stop rule) or more")
    with Bus("rosco-learn") as bus:
        client = _client(bus, Clock(bus), LEARN_PRACTICE)
        goal = learn_practice_goal_t()
        goal.action, goal.max_labels, goal.home = args.action, args.labels, args.home
        columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                   TimeRemainingColumn(), TextColumn("{task.fields[state]}"))
        with Progress(*columns) as progress:
            bar = progress.add_task(f"practising {args.action}", total=args.labels or None, state="starting")
            first: list[int] = []

            def show(msg: learn_feedback_t) -> None:
                first.append(msg.labels) if not first else None
                margin = f", {msg.in_margin} in the margin" if msg.in_margin >= 0 else ""
                progress.update(bar, completed=msg.labels - first[0],
                                state=f"{msg.successes}+ {msg.failures}- {msg.phase}: {msg.text} "
                                      f"(pose {msg.practice_pose}{margin})")
            handle = client.send_goal(goal, feedback_cb=show)
            try:
                while not handle.wait(0.5):
                    pass
            except KeyboardInterrupt:
                progress.update(bar, state="stopping after the try under way ...")
                handle.cancel()
                handle.wait(CANCEL_WAIT_S)
    result = handle.result
    if handle.status is GoalStatus.SUCCEEDED and result is not None:
        print(f"{args.action}: {result.labels} new labels ({result.successes} successes, {result.failures} "
              f"failures in all); {result.stop_reason or 'it can practise more'}")
        return 0
    if handle.status is GoalStatus.PREEMPTED:
        print(f"{args.action}: practice stopped; every label so far is kept ({handle.text})")
        return 130
    raise UserError(f"practice of '{args.action}' {handle.status.name.lower() if handle.status else 'lost'}: "
                    f"{handle.text or 'see the learner log: `rosco log learner`'}")


def run_action(args: argparse.Namespace) -> int:
    from executive.cli import StatusFollower, follow_run, start_run

    with open_store(args.home) as store:
        check_action(store, args.action)
        action = store.action(args.action)
    with Bus("rosco-learn") as bus:
        follower = StatusFollower(bus)
        run_id = start_run(bus, follower, Path(action.behavior), deployment=action.deployment, home=args.home,
                           learning_mode=args.mode)
        return follow_run(bus, follower, run_id)
