"""`rosco demo` (`make demo`): the product's main job on the embedded default home.

It launches the default process set (headless, or in PyBullet's window with --gui), runs the
light-switch behavior on its deployment `living_light` the way a user would (`rosco run
--deployment living_light`), prints each node as it runs, takes the set down cleanly, and
exits 0 only if the behavior succeeded and the room's light really changed.

The light's state comes from the simulator's ground-truth channel. That channel is for
evaluation only, and the demo is an evaluation: no service or behavior reads it.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import threading

import psutil
from lcmtypes import ground_truth_t

from executive.cli import StatusFollower, follow_run, start_run
from rosco.bus import Bus, lcm_url
from rosco.clock import Clock
from rosco.errors import UserError
from rosco.launch.cli import status_table
from rosco.launch.handle import launched
from homes.deployments import DeploymentStore, behavior_path

DEPLOYMENT = "living_light"      # in the default home, a deployment is named like its mechanism
GROUND_TRUTH = "sim/ground_truth"
TRUTH_TIMEOUT_S = 10.0


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("demo", help="run the light-switch behavior on its deployment in the default home")
    p.add_argument("--gui", action="store_true", help="show the simulation in PyBullet's window")
    p.set_defaults(func=run)


class GroundTruth:
    """The newest ground-truth message, and a wait for one stamped after a given sim time."""

    def __init__(self, bus: Bus) -> None:
        self._latest: ground_truth_t | None = None
        self._cond = threading.Condition()
        bus.subscribe(GROUND_TRUTH, ground_truth_t, self._on_truth)

    def _on_truth(self, msg: ground_truth_t) -> None:
        with self._cond:
            self._latest = msg
            self._cond.notify_all()

    def after(self, sim_time: float) -> ground_truth_t:
        with self._cond:
            if not self._cond.wait_for(lambda: self._latest is not None and
                                       self._latest.header.utime / 1e6 > sim_time, TRUTH_TIMEOUT_S):
                raise UserError(f"the simulator sent no ground truth within {TRUTH_TIMEOUT_S:g} s")
            assert self._latest is not None
            return self._latest


def switch_and_light(truth: ground_truth_t, switch: str) -> tuple[bool, str, bool]:
    """(switch on?, the room it controls, that room's light on?)"""
    states = {m.name: json.loads(m.state_json) for m in truth.mechanisms}
    if switch not in states or "controls" not in states[switch]:
        raise UserError(f"the home has no light switch '{switch}' that controls a room")
    room = states[switch]["controls"]
    return bool(states[switch]["on"]), room, bool(json.loads(truth.lights_json)[room])


def on_off(on: bool) -> str:
    return "on" if on else "off"


def run(args: argparse.Namespace) -> int:
    if args.gui and not os.environ.get("DISPLAY"):
        raise UserError("make demo GUI=1 (rosco demo --gui) needs a display, and DISPLAY is not set: "
                        "run it on a desktop session, or without GUI=1")
    deployment = DeploymentStore("default").get(DEPLOYMENT)
    behavior = behavior_path(deployment.behavior)
    if behavior is None:
        raise UserError(f"deployment '{DEPLOYMENT}' runs {deployment.behavior}, which does not exist")
    url = lcm_url()
    # The demo's robot has a calibrated head camera (its deployment's offset was set with one);
    # ROSCO_CAMERA_ERRORS=1 shows what the simulator's default camera errors do to it.
    env = {"ROSCO_CAMERA_ERRORS": os.environ.get("ROSCO_CAMERA_ERRORS", "0")}
    if args.gui:
        env["ROSCO_GUI"] = "1"
    print(f"== launching the default process set on {url}{' with the PyBullet window' if args.gui else ''} "
          f"(camera errors x{env['ROSCO_CAMERA_ERRORS']})", flush=True)
    with launched("default", lcm_url=url, env=env) as launch:
        status = launch.wait_running()
        pids = [p.pid for p in status.processes]
        print(status_table(status))
        with Bus("rosco-demo", url) as bus:
            clock, truth, follower = Clock(bus), GroundTruth(bus), StatusFollower(bus)
            if not clock.wait_for_sim(TRUTH_TIMEOUT_S):
                raise UserError("the simulator publishes no clock")
            switch_before, room, light_before = switch_and_light(truth.after(0.0), DEPLOYMENT)
            print(f"\n== before: switch '{DEPLOYMENT}' {on_off(switch_before)}, "
                  f"{room} light {on_off(light_before)} (ground truth)")
            print(f"\n== rosco run --deployment {DEPLOYMENT}  ({deployment.behavior}, tag {deployment.tag_id})",
                  flush=True)
            code = follow_run(bus, follower, start_run(bus, follower, behavior, deployment=DEPLOYMENT))
            switch_after, _, light_after = switch_and_light(truth.after(clock.now()), DEPLOYMENT)
            print(f"\n== after: switch '{DEPLOYMENT}' {on_off(switch_after)}, {room} light {on_off(light_after)}")
        print("\n== shutting down (SIGINT to the launcher)", flush=True)
    left = [pid for pid in pids if psutil.pid_exists(pid)]
    if launch.proc.returncode != 0 or left:
        print(f"demo: launcher exited with {launch.proc.returncode}; processes still alive: {left}",
              file=sys.stderr)
        return 1
    print(f"== clean shutdown: launcher exited 0, none of {len(pids)} process(es) left")
    if code != 0 or light_after == light_before:
        print(f"demo: FAILED: the behavior exited {code}; the {room} light stayed {on_off(light_before)}",
              file=sys.stderr)
        return 1
    print(f"demo: the {room} light went {on_off(light_before)} -> {on_off(light_after)}")
    return 0
