"""The executive's commands: run, stop, step, continue, status, validate, blocks, trigger."""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from contextlib import ExitStack
from pathlib import Path

from executive import confine
from executive.behavior import BehaviorError, load_behavior
from executive.blocks import Block
from executive.params import Param, did_you_mean, in_unit_of, limits_text
from executive.schema import behavior_schema, params_model, product_blocks
from lcmtypes import executive_command_t, executive_status_t, trigger_t
from rosco.bus import Bus
from rosco.errors import UserError
from rosco.launch.config import real_time_factor
from rosco.runs import COMMAND_CHANNEL, StatusFollower, run_command

EXIT_CODES = {"succeeded": 0, "aborted": 1, "invalid": 2, "preempted": 3}
OTHER_OUTCOME_EXIT = 4
EXECUTIVE_WAIT_S = 15.0
EXECUTIVE_ANSWER_S = 3.0    # stop / step / continue: the executive's status heartbeat is heard well within this
STOP_WAIT_S = 15.0         # a stopped run ends once its active node has halted its motion


def register(subparsers: argparse._SubParsersAction) -> None:
    run = subparsers.add_parser("run", help="run a behavior (or one node of it) on the executive")
    run.add_argument("file", type=Path, nargs="?", help="the behavior file (default: the deployment's)")
    run.add_argument("--deployment", help="run on this deployment: task_frame is its tag's pose and offset")
    run.add_argument("--home", default="default", help="the home of the deployment (default: default)")
    run.add_argument("--node", help="run only this node (its path, e.g. grasp/close_gripper)")
    run.add_argument("--step", action="store_true", help="wait for `rosco step` before each node")
    run.add_argument("--launch", metavar="SET", help="bring this launch set up for the run, take it down after")
    run.add_argument("--rtf", type=real_time_factor, metavar="X|max",
                     help="with --launch: the simulator's speed, X times real time or 'max' (default 1)")
    run.set_defaults(func=run_behavior)
    for name, what in (("stop", "stop the run: the active node is cancelled, motion halts"),
                       ("step", "let the next node start (step mode)"),
                       ("continue", "leave step mode: run the rest on its own")):
        p = subparsers.add_parser(name, help=what)
        p.set_defaults(func=lambda args, command=name: control(command))
    status = subparsers.add_parser("status", help="the executive's status")
    status.add_argument("--follow", action="store_true", help="keep printing changes until Ctrl-C")
    status.set_defaults(func=show_status)
    validate = subparsers.add_parser("validate", help="check behavior files without running them")
    validate.add_argument("files", nargs="+", type=Path)
    validate.set_defaults(func=validate_files)
    blocks = subparsers.add_parser("blocks", help="the building blocks and their parameters")
    blocks.add_argument("name", nargs="?", help="one block in full: its parameters, list items' fields, the joints "
                                                "of joint angles with their limits")
    group = blocks.add_mutually_exclusive_group()
    group.add_argument("--json", action="store_true", help="as JSON")
    group.add_argument("--schema", action="store_true", help="the JSON Schema of behavior files")
    blocks.set_defaults(func=list_blocks)
    trigger = subparsers.add_parser("trigger", help="wake `trigger` nodes")
    trigger.add_argument("name", nargs="?", default="", help="which trigger (default: any)")
    trigger.set_defaults(func=send_trigger)


def control(command: str) -> int:
    """stop / step / continue a run, and say what happened: an executive that does not answer,
    or has nothing running, is an error (exit 2), not silence."""
    with Bus("rosco-cli") as bus:
        follower = StatusFollower(bus)
        status = follower.wait(EXECUTIVE_ANSWER_S)
        if status is None:
            raise UserError(f"no executive answered on {bus.url} within {EXECUTIVE_ANSWER_S:g} s: "
                            "is the set running? (`rosco ps`)")
        if status.state == "idle":
            raise UserError(f"nothing to {command}: the executive is idle"
                            + (f" (its last run, {status.behavior}, ended {status.last_outcome})"
                               if status.behavior else ""))
        msg = executive_command_t()
        msg.command = command
        bus.publish(COMMAND_CHANNEL, msg)
        if command != "stop":
            print(f"{command}: {status.behavior} at {status.active_path or '-'}", flush=True)
            return 0
        deadline = time.monotonic() + STOP_WAIT_S
        while time.monotonic() < deadline:
            later = follower.next(0.5)
            if later is not None and later.run_id == status.run_id and later.state == "idle":
                print(f"stopped {later.behavior} at {status.active_path or '-'}: {later.last_outcome}", flush=True)
                return 0
        raise UserError(f"asked {status.behavior} to stop, but the executive still ran it {STOP_WAIT_S:g} s later "
                        "(see `rosco status` and the executive's log)")


def send_trigger(args: argparse.Namespace) -> int:
    with Bus("rosco-cli") as bus:
        msg = trigger_t()
        msg.name = args.name
        bus.publish("executive/trigger", msg)
    return 0


def run_behavior(args: argparse.Namespace) -> int:
    if args.deployment:
        from homes.deployments import DeploymentStore, behavior_path

        deployment = DeploymentStore(args.home).get(args.deployment)
        found = behavior_path(deployment.behavior)
        if args.file is None:
            if found is None:
                raise UserError(f"deployment '{args.deployment}' runs {deployment.behavior}, which does not exist")
            args.file = found
    if args.file is None:
        raise UserError("name a behavior file, or --deployment NAME")
    if args.rtf and not args.launch:
        raise UserError("--rtf sets the speed of the set that --launch brings up: add --launch default, "
                        "or start the set with `rosco launch default --rtf X`")
    path = _runnable(args.file)
    behavior = load_behavior(path)  # BehaviorError: printed, exit 2, nothing runs
    if args.node and args.node not in dict(behavior.walk()):
        raise UserError(f"{args.file}: no node '{args.node}'; nodes: {', '.join(p for p, _ in behavior.walk())}")
    with ExitStack() as stack:
        if args.launch:
            from rosco.launch.handle import launched

            print(f"== launching '{args.launch}'", flush=True)
            stack.enter_context(launched(args.launch, env={"ROSCO_RTF": args.rtf} if args.rtf else None))
        bus = stack.enter_context(Bus("rosco-run"))
        follower = StatusFollower(bus)
        run_id = start_run(bus, follower, path, node=args.node, step=args.step,
                           deployment=args.deployment, home=args.home)
        if args.step:
            print("step mode: `rosco step` starts the next node, `rosco continue` runs the rest", flush=True)
        return follow_run(bus, follower, run_id)


def start_run(bus: Bus, follower: StatusFollower, file: Path, node: str | None = None, step: bool = False,
              deployment: str | None = None, home: str = "default", learning_mode: str = "") -> str:
    """Waits for an idle executive and asks it to run `file`; returns the run's id.

    The executive reads only files inside its folders (executive.confine): `rosco run` checks
    that before it gets here, where the person can act on it."""
    deadline = time.monotonic() + EXECUTIVE_WAIT_S
    while follower.latest is None:
        if time.monotonic() > deadline:
            raise UserError(f"no executive answered on {bus.url} within {EXECUTIVE_WAIT_S:g} s: "
                            "start one (`rosco launch default`) or use --launch default")
        follower.wait(0.2)
    if follower.latest.state != "idle":
        raise UserError(f"the executive is busy with '{follower.latest.behavior}' ({follower.latest.state}): "
                        "`rosco stop` it first")
    cmd = run_command(str(file.resolve()), deployment or "", home, learning_mode, node=node or "", step=step)
    bus.publish(COMMAND_CHANNEL, cmd)
    return cmd.run_id


def _runnable(file: Path) -> Path:
    try:
        return confine.runnable(file, str(file))
    except confine.OutsideRoots as err:
        raise UserError(err.reason) from None


def follow_run(bus: Bus, follower: StatusFollower, run_id: str) -> int:
    """Prints each node as it starts and ends; returns the exit code of the outcome.

    Ctrl-C sends `stop` and keeps following, so the preempted outcome is still printed."""
    printed: dict[str, str] = {}
    heard_at = time.monotonic()
    while True:
        try:
            status = follower.next(0.5)
        except KeyboardInterrupt:
            print("stopping the run ...", file=sys.stderr, flush=True)
            cmd = executive_command_t()
            cmd.command = "stop"
            bus.publish(COMMAND_CHANNEL, cmd)
            continue
        if status is None:
            if time.monotonic() - heard_at > EXECUTIVE_WAIT_S:
                raise UserError(f"the executive fell silent for {EXECUTIVE_WAIT_S:g} s during the run "
                                "(see `rosco ps` and its log)")
            continue
        heard_at = time.monotonic()
        if status.run_id != run_id:
            if printed:       # ours was under way: an executive that forgot it restarted
                raise UserError("the executive lost the run (it restarted?): see `rosco ps` and its log")
            continue
        for node in status.nodes:
            key = f"{node.status}:{node.outcome}"
            if printed.get(node.path) == key or node.status == "pending":
                continue
            printed[node.path] = key
            if node.status == "waiting":
                print(f"  . {node.path} ({node.block}) waits for `rosco step`", flush=True)
            elif node.status == "active":
                print(f"  > {node.path} ({node.block})", flush=True)
            else:
                why = f": {node.reason}" if node.reason else ""
                print(f"  < {node.path} -> {node.outcome} ({node.duration_s:.1f} s){why}", flush=True)
        if status.state == "idle" and status.last_outcome:
            print(run_summary(status), flush=True)
            return EXIT_CODES.get(status.last_outcome, OTHER_OUTCOME_EXIT)


def run_summary(status: executive_status_t) -> str:
    """The run's last line: its outcome, how long it took (sim s), how many nodes ran, and why it
    ended so when it did not succeed."""
    done = [n for n in status.nodes if n.status == "done"]
    took = sum(n.duration_s for n in status.nodes if "/" not in n.path)
    aborted = [n for n in done if n.outcome == "aborted"]
    line = f"{status.behavior}: {status.last_outcome} after {took:.1f} s, {len(done)} node{'s' * (len(done) != 1)} ran"
    if aborted:
        line += f", {len(aborted)} aborted"
    if status.reason and status.last_outcome != "succeeded":
        line += f" ({status.reason})"
    return line


def show_status(args: argparse.Namespace) -> int:
    with Bus("rosco-status") as bus:
        follower = StatusFollower(bus)
        status = follower.wait(3.0)
        if status is None:
            raise UserError(f"no executive status heard on {bus.url}: is the executive running? (`rosco ps`)")
        while True:
            print(f"{status.state}  behavior={status.behavior or '-'}  active={status.active_path or '-'}  "
                  f"last={status.last_outcome or '-'}{'  reason=' + status.reason if status.reason else ''}", flush=True)
            if not args.follow:
                return 0
            status = follower.next(5.0) or status


def validate_files(args: argparse.Namespace) -> int:
    bad = 0
    for path in args.files:
        try:
            behavior = load_behavior(path)
        except BehaviorError as err:
            bad += 1
            print(err, file=sys.stderr)
        else:
            print(f"ok: {path} ({behavior.name}, {len(behavior.walk())} nodes)")
    return 2 if bad else 0


def list_blocks(args: argparse.Namespace) -> int:
    """The blocks, their parameters and outcomes (or one block in full); their models' JSON Schema,
    the same the validator uses."""
    blocks = product_blocks()
    if args.schema:
        if args.name:
            raise UserError("--schema is the schema of whole behavior files: leave out the block's name "
                            f"(`rosco blocks {args.name} --json` gives its parameters' schema)")
        print(json.dumps(behavior_schema(), indent=2))
        return 0
    if args.name:
        if args.name not in blocks:
            raise UserError(f"unknown block '{args.name}'"
                            f"{did_you_mean(args.name, blocks) or '; see `rosco blocks` for the list'}")
        blocks = {args.name: blocks[args.name]}
    if args.json:
        print(json.dumps({name: {"doc": b.doc, "outcomes": list(b.all_outcomes()), "container": b.container,
                                 "params": params_model(b).model_json_schema()}
                          for name, b in blocks.items()}, indent=2))
        return 0
    if args.name:
        print(block_text(blocks[args.name]))
        return 0
    for name, block in blocks.items():
        print(f"{name}: {block.doc}")
        print(f"    outcomes: {', '.join(block.all_outcomes())}{'  (holds a child machine)' if block.container else ''}")
        for param in block.params:
            print(f"    {param.name}: {param.describe()} - {param.doc}")
            for item in param.item if isinstance(param.item, tuple) else ():
                print(f"      each {param.each or 'item'}: {item.name}: {item.describe()} - {item.doc}")
    return 0


def block_text(block: type[Block]) -> str:
    """One block in full (`rosco blocks NAME`): every parameter and list item's field, the joints of
    joint angles in order with their pr2.urdf limits, and the arm poses the block moves to."""
    lines = [f"{block.name}: {block.doc}",
             f"outcomes: {', '.join(block.all_outcomes())}{'  (holds a child machine)' if block.container else ''}",
             "parameters:" if block.params else "parameters: none"]
    for param in block.params:
        lines += _param_lines(param, "  ")
    groups: dict[tuple[str, ...], list[str]] = {}
    for pose, angles in block.poses.items():
        groups.setdefault(tuple(angles), []).append(pose)
    if groups:
        lines.append("poses it moves to (pr2_description's presets):")
    for joints, poses in groups.items():
        lines += _joint_rows(joints, "deg", "  ", {pose: block.poses[pose] for pose in poses})
    return "\n".join(lines)


def _param_lines(param: Param, indent: str) -> list[str]:
    lines = [f"{indent}{param.name}: {param.describe()} - {param.doc}"]
    if param.kind == "joints":
        lines += _joint_rows(param.joints, param.unit, indent + "  ")
    if isinstance(param.item, tuple):
        lines.append(f"{indent}  each {param.each or 'item'} has:")
        for item in param.item:
            lines += _param_lines(item, indent + "    ")
    return lines


def _joint_rows(joints: tuple[str, ...], unit: str, indent: str,
                poses: dict[str, dict[str, float]] | None = None) -> list[str]:
    """A table of joints in the order values are written: number, name, limits (and poses, in deg)."""
    poses = poses or {}
    rows = [(f"{indent}{'':>2}  {'joint':<24}{'limits (pr2.urdf)':<20}" + "".join(f"{p:>14}" for p in poses)).rstrip()]
    for number, joint in enumerate(joints, start=1):
        limits = limits_text(Param(joint, "float", joint, unit=unit, joint=joint))
        rows.append((f"{indent}{number:>2}  {joint:<24}{limits:<20}"
                     + "".join(f"{in_unit_of(round(math.degrees(p[joint]), 1), 'deg'):>14}" for p in poses.values()))
                    .rstrip())
    return rows
