"""`rosco where`: where the robot is, in a person's terms.

Its pose on the map by the base's own estimate (`base/pose`), the room the home's floor plan
(`homes/<home>/site.yaml` rooms) puts it in, and the tags the head camera sees now (one
perception/detect_tags look) with the deployments hung from them. It asks the running set and
reads the home's site data; never the simulator's ground truth, so it says the same on a real
robot. `rosco sim place` prints it after a move; `rosco deploy` uses its look to learn where a
deployment's tag is on the map.
"""
from __future__ import annotations

import argparse
import json
import math
import threading
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from homes import site
from homes.deployments import DeploymentStore, Offset
from lcmtypes import base_pose_t, detect_tags_goal_t
from rosco.actions import ActionClient, GoalStatus
from rosco.bus import Bus
from rosco.channels import DETECT_TAGS
from rosco.clock import Clock
from rosco.errors import UserError
from rosco.frames import Transform
from services.base import POSE_CHANNEL

ANSWER_WAIT_S = 3.0        # base/pose comes at 20 Hz, action heartbeats at 10 Hz: silence this long is no set
LOOK_WAIT_S = 30.0         # one look renders 1-2.4 s on a loaded host (more below real time)
LOOK_FOR_IDS_S = 2.0       # sim s a look for given ids goes on before it says which are missing


@dataclass(frozen=True)
class SeenTag:
    """A tag in the head camera's view: its pose on the map and how far it is from the camera."""

    id: int
    in_map: Transform
    distance_m: float


def yaw_of(quat_xyzw: Sequence[float]) -> float:
    x, y, z, w = quat_xyzw
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def base_estimate(bus: Bus, wait_s: float = ANSWER_WAIT_S) -> base_pose_t:
    """The base's newest estimate of where it is on the map; a UserError when no base answers."""
    heard: list[base_pose_t] = []
    arrived = threading.Event()

    def on_pose(msg: base_pose_t) -> None:
        heard.append(msg)
        arrived.set()

    sub = bus.subscribe(POSE_CHANNEL, base_pose_t, on_pose)
    try:
        if not arrived.wait(wait_s):
            raise UserError(f"no base answered on {bus.url} within {wait_s:g} s (nothing on {POSE_CHANNEL}): "
                            f"start the set with `rosco launch default` (`rosco ps` shows what runs)")
    finally:
        bus.unsubscribe(sub)
    return heard[-1]


def look(bus: Bus, clock: Clock, estimate: base_pose_t, ids: Sequence[int] = (),
         wait_s: float = ANSWER_WAIT_S) -> list[SeenTag]:
    """One look of the head camera: the tags in view (of `ids`, if given), placed on the map by the
    base's estimate. A UserError when no perception answers."""
    tags = ActionClient(bus, clock, DETECT_TAGS)
    try:
        if not tags.wait_for_server(wait_s):
            raise UserError(f"no perception answered on {bus.url} within {wait_s:g} s: start the set with "
                            f"`rosco launch default` (`rosco ps` shows what runs)")
        goal = detect_tags_goal_t()
        goal.ids, goal.n = list(ids), len(ids)
        goal.timeout_s = LOOK_FOR_IDS_S if ids else 0.0
        done = tags.call(goal, timeout=LOOK_WAIT_S, server_timeout=wait_s)
    finally:
        tags.close()
    if done.status is not GoalStatus.SUCCEEDED:
        raise UserError(f"perception did not look ({done.status.name.lower() if done.status else 'no answer'}"
                        f"{': ' + done.text if done.text else ''}): see its log (`rosco ps`)")
    detections = done.result.detections
    base = Transform.from_xyz_quat(estimate.pose.position, estimate.pose.orientation)
    camera = Transform.from_xyz_quat(detections.camera_in_base.position, detections.camera_in_base.orientation)
    seen = []
    for tag in detections.tags:
        in_camera = Transform.from_xyz_quat(tag.pose_in_camera.position, tag.pose_in_camera.orientation)
        seen.append(SeenTag(tag.id, base * camera * in_camera, float(np.linalg.norm(in_camera.translation))))
    return sorted(seen, key=lambda t: t.distance_m)


def whereabouts(bus: Bus, clock: Clock, home: str) -> dict[str, Any]:
    """Pose, room and tags in view with their deployments, as `rosco where --json` prints them."""
    estimate = base_estimate(bus)
    x, y, _ = estimate.pose.position
    by_tag: dict[int, list[str]] = {}
    for deployment in DeploymentStore(home).list():
        by_tag.setdefault(deployment.tag_id, []).append(deployment.name)
    tags = []
    for tag in look(bus, clock, estimate):
        pose = Offset.of(tag.in_map)
        tags.append({"id": tag.id, "distance_m": round(tag.distance_m, 3),
                     "xyz": [round(v, 4) for v in pose.xyz], "rpy_deg": [round(v, 2) + 0.0 for v in pose.rpy_deg],
                     "deployments": by_tag.get(tag.id, [])})
    return {"home": home,
            "pose": {"frame": "map", "x": round(x, 4), "y": round(y, 4),
                     "yaw_deg": round(math.degrees(yaw_of(estimate.pose.orientation)), 2) + 0.0,   # no -0.0
                     "sigma_xy_m": round(estimate.sigma_xy, 4), "localized": bool(estimate.localized)},
            "room": site(home).room_at(x, y),
            "tags": tags}


def describe(report: dict[str, Any]) -> list[str]:
    """The report in a person's words, one line each."""
    pose = report["pose"]
    lines = [f"on the map: x {pose['x']:.3f} m, y {pose['y']:.3f} m, yaw {pose['yaw_deg']:.1f} deg "
             f"(the base's estimate, ±{pose['sigma_xy_m'] * 100:.1f} cm)"]
    if not pose["localized"]:
        lines.append("            NOT localized: its laser no longer matches the map; tell it where it is "
                     "(on the simulator `rosco sim place NAME|X,Y,YAW`)")
    lines.append(f"room:       {report['room'] or 'outside the rooms of home ' + repr(report['home'])}")
    if not report["tags"]:
        lines.append("in view:    no tag in view")
    for k, tag in enumerate(report["tags"]):
        deployments = (f"deployment{'s' if len(tag['deployments']) > 1 else ''} {', '.join(tag['deployments'])}"
                       if tag["deployments"] else "no deployment")
        lines.append(f"{'in view:' if k == 0 else '':<12}tag {tag['id']} at {tag['distance_m']:.2f} m: {deployments}")
    return lines


def register(subparsers: argparse._SubParsersAction) -> None:
    where = subparsers.add_parser("where", help="where the robot is: pose on the map, room, tags in view "
                                                "and their deployments")
    where.add_argument("--home", default="default", help="the home's site data and deployments (default: default)")
    where.add_argument("--json", action="store_true", help="print JSON (tag poses on the map included)")
    where.set_defaults(func=run_where)


def run_where(args: argparse.Namespace) -> int:
    site(args.home)    # an unknown home is a mistake before anything is asked
    with Bus("rosco-where") as bus:
        report = whereabouts(bus, Clock(bus), args.home)
    print(json.dumps(report, indent=2) if args.json else "\n".join(describe(report)))
    return 0
