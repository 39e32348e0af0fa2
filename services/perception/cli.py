"""`rosco click` (a clicked 3D point) and `rosco deploy ...` (behaviors bound to tags, per home).

Numbers are read here, not by argparse, so every mistake is one line that says what to type.
`deploy adjust` takes a person's words: forward, left, up as the robot facing the tag sees
them (up is against gravity), and stores the change in the tag's axes; to know which way is up
at the tag it uses the tag's pose on the map that the deployment keeps, learned from a look of
perception's (`deploy add` with the set running, or the first adjust).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import replace
from pathlib import Path

from homes.deployments import (Deployment, DeploymentError, DeploymentStore, Offset, behavior_path,
                               check_deployment, check_tag, where_to_look)
from rosco.errors import UserError

ADD_LOOK_WAIT_S = 1.0       # `deploy add` looks for the tag only if a set answers this soon (else offline)
ADJUST_LOOK_WAIT_S = 3.0    # `deploy adjust` needs the look: it waits as long as `rosco where` does
# --dx --dy --dz, --droll --dpitch --dyaw in the robot's view: what + and - mean, in words.
MOVES = (("forward (away from the robot)", "back (toward the robot)"), ("left", "right"), ("up", "down"))
TURNS = (("rolled {} {} clockwise as the robot sees it", "rolled {} {} counterclockwise as the robot sees it"),
         ("tipped {} {} with its top away from the robot", "tipped {} {} with its top toward the robot"),
         ("turned {} {} to the left", "turned {} {} to the right"))


def register(subparsers: argparse._SubParsersAction) -> None:
    click = subparsers.add_parser("click", help="publish a clicked 3D point (create_origin waits for one)")
    click.add_argument("xyz", nargs=3, metavar=("X", "Y", "Z"), help="the point, metres")
    click.add_argument("--frame", default="base_footprint", help="frame of the point (default base_footprint)")
    click.set_defaults(func=run_click)

    deploy = subparsers.add_parser("deploy", help="bind behaviors to task frames next to tags, per home")
    commands = deploy.add_subparsers(dest="deploy_command", metavar="ACTION", required=True)
    home = argparse.ArgumentParser(add_help=False)
    home.add_argument("--home", default="default", help="the home whose deployments these are (default: default)")

    add = commands.add_parser("add", parents=[home], help="store a new deployment")
    add.add_argument("name", help="the deployment (its task frame is task_NAME)")
    add.add_argument("--behavior", required=True, metavar="FILE", help="the behavior file (.yaml)")
    add.add_argument("--tag", required=True, metavar="ID", help="the ArUco tag id near the mechanism")
    add.add_argument("--offset", nargs=6, default=["0"] * 6, metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
                     help="task frame in the tag's frame: metres and degrees (default: the tag itself)")
    add.add_argument("--note", default="", help="what it is for, e.g. 'top drawer, bar handle'")
    add.add_argument("--allow-missing", action="store_true",
                     help="store it even though the behavior file does not exist yet (with a warning)")
    add.set_defaults(func=run_add)

    listing = commands.add_parser("list", parents=[home], help="list the home's deployments")
    listing.add_argument("--json", action="store_true", help="print JSON")
    listing.set_defaults(func=run_list)

    show = commands.add_parser("show", parents=[home], help="one deployment with its recent changes")
    show.add_argument("name")
    show.add_argument("--json", action="store_true", help="print JSON")
    show.set_defaults(func=run_show)

    adjust = commands.add_parser(
        "adjust", parents=[home], help="nudge a deployment's task frame after a miss, as the robot facing its tag "
                                       "sees it: x forward, y left, z up (gravity's)",
        description="Moves and turns the task frame in the robot's view: as seen by the robot standing in front "
                    "of the tag and facing it, x is forward (away from the robot), y left, z up against gravity, "
                    "however the tag is mounted. The change is stored in the tag's axes.")
    adjust.add_argument("name")
    for axis, what in (("dx", "move it forward, away from the robot (m; negative: back toward it)"),
                       ("dy", "move it to the robot's left (m; negative: right)"),
                       ("dz", "move it up (m; negative: down)"),
                       ("droll", "turn it about forward (deg; positive: clockwise as the robot sees it)"),
                       ("dpitch", "turn it about left (deg; positive: its top away from the robot)"),
                       ("dyaw", "turn it about up (deg; positive: to the left)")):
        adjust.add_argument(f"--{axis}", default="0", metavar="M" if "(m" in what else "DEG", help=what)
    adjust.set_defaults(func=run_adjust)

    remove = commands.add_parser("remove", parents=[home], help="delete a deployment")
    remove.add_argument("name")
    remove.set_defaults(func=run_remove)

    load = commands.add_parser("import", parents=[home], help="add the deployments of a YAML file (all or none)")
    load.add_argument("file", nargs="?", help="deployments file (default: the home's shipped one)")
    load.add_argument("--replace", action="store_true", help="overwrite deployments with the same name")
    load.set_defaults(func=run_import)


def number(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise UserError(f"{what}: {text!r} is not a number") from None
    if not math.isfinite(value):
        raise UserError(f"{what}: {text!r} is not a finite number")
    return value


def tag_id(text: str) -> int:
    try:
        return check_tag(int(text))
    except ValueError:
        raise UserError(f"--tag: {text!r} is not a whole number (an ArUco id such as 3)") from None


def run_click(args: argparse.Namespace) -> int:
    from rosco.bus import Bus
    from rosco.clicks import publish_click
    from rosco.clock import Clock

    xyz = tuple(number(v, f"{axis} (m)") for axis, v in zip("XYZ", args.xyz))
    if not args.frame.strip():
        raise UserError("--frame must name a frame, e.g. base_footprint or odom")
    with Bus("rosco-click") as bus:
        clock = Clock(bus)
        clock.wait_for_sim(0.3)   # stamp it in sim time when a simulator runs
        publish_click(bus, clock, xyz, args.frame)
    print(f"clicked ({xyz[0]:.3f}, {xyz[1]:.3f}, {xyz[2]:.3f}) in '{args.frame}' on {bus.url}")
    return 0


def run_add(args: argparse.Namespace) -> int:
    values = [number(v, f"--offset {name}") for v, name in zip(args.offset, ("X", "Y", "Z", "ROLL", "PITCH", "YAW"))]
    deployment = check_deployment(Deployment(args.name, args.behavior, tag_id(args.tag),
                                             Offset(tuple(values[:3]), tuple(values[3:])), args.note))
    found = behavior_path(args.behavior)
    if found is None and not args.allow_missing:
        raise DeploymentError(f"behavior file '{args.behavior}' not found (looked in {Path.cwd()} and the ROSCo "
                              f"checkout): save the behavior first, or pass --allow-missing to deploy it ahead")
    store = DeploymentStore(args.home)
    if store.exists(deployment.name):     # before the look: a mistake is said at once
        raise store.already_exists(deployment.name)
    tag_pose, why_not = seen_tag_pose(deployment.tag_id, ADD_LOOK_WAIT_S)
    stored = store.add(replace(deployment, tag_pose=tag_pose))
    if found is None:
        print(f"warning: behavior file '{args.behavior}' does not exist yet: deployment '{stored.name}' is stored "
              f"but cannot run until it does", file=sys.stderr)
    print(f"added deployment '{stored.name}' in home '{args.home}': {describe(stored)}")
    print(f"  tag {stored.tag_id} seen on the map at {xyz_text(tag_pose)} m" if tag_pose else
          f"  tag {stored.tag_id}'s pose on the map is not known yet ({why_not}): `rosco deploy adjust` looks "
          f"for it when it needs to know which way is up there")
    return 0


def run_list(args: argparse.Namespace) -> int:
    store = DeploymentStore(args.home)
    deployments = store.list()
    if args.json:
        print(json.dumps([dict(d.as_dict(), behavior_found=behavior_path(d.behavior) is not None)
                          for d in deployments], indent=2))
        return 0
    print(f"home '{args.home}': {len(deployments)} deployment(s) in {store.path}")
    if deployments:
        width = max(len(d.name) for d in deployments)
        print(f"{'NAME':<{width}}  TAG  {'OFFSET xyz (m)':<23}  {'rpy (deg)':<20}  REV  BEHAVIOR")
        for d in deployments:
            missing = "" if behavior_path(d.behavior) else "  (file missing)"
            print(f"{d.name:<{width}}  {d.tag_id:>3}  {xyz_text(d.offset):<23}  {rpy_text(d.offset):<20}  "
                  f"{d.revision:>3}  {d.behavior}{missing}")
    return 0


def run_show(args: argparse.Namespace) -> int:
    store = DeploymentStore(args.home)
    d = store.get(args.name)
    history = store.history(args.name, limit=5)
    found = behavior_path(d.behavior)
    if args.json:
        print(json.dumps(dict(d.as_dict(), behavior_found=found is not None, history=[
            {"revision": c.revision, "at": c.at, "change": c.change,
             "offset": {"xyz": list(c.offset.xyz), "rpy_deg": list(c.offset.rpy_deg)}} for c in history]), indent=2))
        return 0
    print(f"deployment '{d.name}' in home '{args.home}'")
    print(f"  behavior:  {d.behavior}" + ("" if found else "  (file missing: save it before running)"))
    print(f"  tag:       {d.tag_id} (frame {d.tag_frame})" + (
        f", seen on the map at xyz {xyz_text(d.tag_pose)} m, rpy {rpy_text(d.tag_pose)} deg" if d.tag_pose else
        ", not seen yet"))
    print(f"  offset:    xyz {xyz_text(d.offset)} m, rpy {rpy_text(d.offset)} deg")
    print(f"  frame:     {d.frame} (child of {d.tag_frame})")
    if d.note:
        print(f"  note:      {d.note}")
    print(f"  revision:  {d.revision}, updated {d.updated}")
    for c in history:
        print(f"    r{c.revision:<3} {c.at}  {c.change:<7} xyz {xyz_text(c.offset)}  rpy {rpy_text(c.offset)}")
    return 0


def run_adjust(args: argparse.Namespace) -> int:
    deltas = [number(getattr(args, a), f"--{a}") for a in ("dx", "dy", "dz", "droll", "dpitch", "dyaw")]
    if not any(deltas):
        raise UserError("nothing to adjust: give at least one of --dx --dy --dz (m) or --droll --dpitch --dyaw (deg)")
    store = DeploymentStore(args.home)
    deployment = store.get(args.name)
    tag_pose = None
    if deployment.tag_pose is None:    # which way is up at the tag: one look, kept for next time
        tag_pose, why_not = seen_tag_pose(deployment.tag_id)
        if tag_pose is None:
            raise DeploymentError(f"deployment '{deployment.name}' does not know how tag {deployment.tag_id} is "
                                  f"mounted yet, so up and forward there are unknown ({why_not}): "
                                  f"{where_to_look(deployment, args.home)}; then adjust again")
    before, after = store.adjust(args.name, tuple(deltas[:3]), tuple(deltas[3:]), axes="view", tag_pose=tag_pose)
    if tag_pose is not None:
        print(f"tag {after.tag_id} seen on the map at {xyz_text(tag_pose)} m: kept with the deployment")
    print(f"adjusted '{after.name}': {in_words(deltas)}")
    print(f"  stored offset, in tag {after.tag_id}'s axes (x to the marker's right, y to its top, z out of it): "
          f"xyz {xyz_text(before.offset)} -> {xyz_text(after.offset)} m, "
          f"rpy {rpy_text(before.offset)} -> {rpy_text(after.offset)} deg (revision {after.revision})")
    return 0


def in_words(deltas: list[float]) -> str:
    """What an adjust did, in the robot's view: "moved the task frame 1.0 cm up, turned it 5.0° to the left"."""
    moves = [f"{abs(v) * 100:.1f} cm {plus if v > 0 else minus}" for v, (plus, minus) in zip(deltas[:3], MOVES) if v]
    said = [f"moved the task frame {' and '.join(moves)}"] if moves else []
    for v, (plus, minus) in zip(deltas[3:], TURNS):
        if v:
            said.append((plus if v > 0 else minus).format("it" if said else "the task frame", f"{abs(v):.1f}°"))
    return ", ".join(said)


def seen_tag_pose(tag: int, wait_s: float = ADJUST_LOOK_WAIT_S) -> tuple[Offset | None, str]:
    """The tag's pose on the map from one look of the running set's perception, or None and why not."""
    from rosco.bus import Bus
    from rosco.clock import Clock
    from services.where import base_estimate, look

    with Bus("rosco-deploy") as bus:
        try:
            seen = look(bus, Clock(bus), base_estimate(bus, wait_s), [tag], wait_s)
        except UserError as err:
            return None, str(err)
    match = next((t for t in seen if t.id == tag), None)
    return (Offset.of(match.in_map), "") if match else (None, f"tag {tag} is not in the head camera's view")


def run_remove(args: argparse.Namespace) -> int:
    gone = DeploymentStore(args.home).remove(args.name)
    print(f"removed deployment '{gone.name}' from home '{args.home}' (was {describe(gone)})")
    return 0


def run_import(args: argparse.Namespace) -> int:
    store = DeploymentStore(args.home)
    path = Path(args.file) if args.file else store.shipped
    if not args.file and not path.is_file():
        raise UserError(f"home '{args.home}' ships no deployments file ({path}): name the file to import")
    done = store.import_file(path, replace_existing=args.replace)
    print(f"imported {path} into home '{args.home}': {len(done['added'])} added, {len(done['replaced'])} replaced, "
          f"{len(done['skipped'])} skipped" + (f" (already there: {', '.join(done['skipped'])}; --replace "
                                              f"overwrites them)" if done["skipped"] else ""))
    return 0


def xyz_text(offset: Offset) -> str:
    return " ".join(f"{v:+.3f}" for v in offset.xyz)


def rpy_text(offset: Offset) -> str:
    return " ".join(f"{v:+.1f}" for v in offset.rpy_deg)


def describe(d: Deployment) -> str:
    return f"{d.behavior} at tag {d.tag_id}, offset xyz {xyz_text(d.offset)} m, rpy {rpy_text(d.offset)} deg"
