"""`rosco sim place NAME|X,Y,YAW`: put the simulated robot somewhere, as a person would carry it.

Two steps, as on a real robot that was carried: the simulator moves it (its `sim/reset_robot`
action with a start pose; the wheels see nothing, so odometry runs on), and the base is told
where it now is (an initial pose on `base/initial_pose`, rviz's "2D pose estimate"), around
which its localizer searches the laser's view. Then it prints where the robot is, as `rosco
where` does. A simulator-only command: on a real robot nothing answers the reset, and it says so.
"""
from __future__ import annotations

import argparse
import math

import numpy as np

from homes import map_file, site
from homes.occupancy import OccupancyMap
from lcmtypes import reset_robot_goal_t
from rosco.actions import ActionClient, GoalStatus
from rosco.bus import Bus
from rosco.channels import RESET_ROBOT
from rosco.clock import Clock
from rosco.errors import UserError
from services.base.client import BaseClient
from services.where import base_estimate, describe, whereabouts

BASE_HALF_WIDTH_M = 0.325      # docs/pr2.md §Navigation: the base is 0.65 m square
BRIDGE_WAIT_S = 3.0            # the bridge's action heartbeat is 10 Hz, its clock 120 Hz
RESET_WAIT_S = 30.0
RELOCALIZED_WAIT_S = 30.0      # wall s for the localizer's search (seconds of sim time at rtf 1)
RELOCALIZED_M = 0.1            # the estimate is this close to where the robot was put
# A person's "2D pose estimate" is worth a few centimetres and degrees; the localizer finds the rest.
INITIAL_SIGMA_XY_M, INITIAL_SIGMA_YAW = 0.05, 0.05


def register(subparsers: argparse._SubParsersAction) -> None:
    sim = subparsers.add_parser("sim", help="simulator-only commands (place the robot)")
    commands = sim.add_subparsers(dest="sim_command", metavar="ACTION", required=True)
    place = commands.add_parser(
        "place", help="put the robot at a pose the home names or at X,Y,YAW (m, m, degrees); the base follows",
        description="Moves the simulated robot (as if carried: odometry runs on) and tells the base where it now "
                    "is, then prints where the robot is (`rosco where`). POSE: a pose the home names "
                    "(homes/HOME/site.yaml robot_start.poses, one in front of each deployment, as ROSCO_START_POSE "
                    "takes it), or x,y,yaw: metres on the map and yaw in degrees, e.g. 2.5,2.0,90.")
    place.add_argument("pose", metavar="NAME|X,Y,YAW", help="a named pose, or x,y (m) and yaw (degrees); a "
                                                             "negative x after --, e.g. -- -1,2,0")
    place.add_argument("--home", default="default", help="the home's site data and map (default: default)")
    place.set_defaults(func=run_place)


def run_place(args: argparse.Namespace) -> int:
    home = site(args.home)
    x, y, yaw = home.start_pose(args.pose, f"pose {args.pose!r}")
    grid = OccupancyMap.load(map_file(args.home))
    clearance = grid.clearance(x, y)
    if clearance < BASE_HALF_WIDTH_M:
        cell = grid.to_cell(np.array([x, y]))
        where = ("outside" if not (grid.inside(cell) and grid.known[cell[0], cell[1]]) else
                 "in an obstacle on" if clearance == 0 else f"only {clearance:.2f} m from an obstacle on")
        raise UserError(f"({x:g}, {y:g}) is {where} home '{args.home}''s map: the base needs "
                        f"{BASE_HALF_WIDTH_M:g} m all round; pick a free spot, or a named pose: "
                        f"{', '.join(sorted(home.robot_start.poses))}")
    with Bus("rosco-sim") as bus:
        clock = Clock(bus)
        resets, base = ActionClient(bus, clock, RESET_ROBOT), BaseClient(bus, clock)
        try:
            if not (resets.wait_for_server(BRIDGE_WAIT_S) and clock.wait_for_sim(BRIDGE_WAIT_S)):
                raise UserError(f"rosco sim place works only on the simulator: no sim bridge answered within "
                                f"{BRIDGE_WAIT_S:g} s on {bus.url} (start one with `rosco launch default`; a real "
                                f"robot is driven there)")
            base_estimate(bus)      # a base that will follow, or the set is not running
            goal = reset_robot_goal_t()
            goal.start_pose = args.pose
            done = resets.call(goal, timeout=RESET_WAIT_S)
            if done.status is not GoalStatus.SUCCEEDED:
                raise UserError(f"the simulator did not place the robot: {done.text or 'no answer'}")
            stamp = clock.now_utime()
            base.set_initial_pose(x, y, yaw, stamp_utime=stamp, sigma_xy=INITIAL_SIGMA_XY_M,
                                  sigma_yaw=INITIAL_SIGMA_YAW)
            if not base.wait_for_estimate(lambda m: m.header.utime > stamp and m.localized and math.hypot(
                    m.pose.position[0] - x, m.pose.position[1] - y) < RELOCALIZED_M, RELOCALIZED_WAIT_S):
                raise UserError(f"the robot is at {args.pose}, but the base did not localize there within "
                                f"{RELOCALIZED_WAIT_S:g} s: see its log; `rosco where` shows its estimate")
            print(f"placed the robot at {args.pose} (x {x:.3f} m, y {y:.3f} m, yaw {math.degrees(yaw):.1f} deg); "
                  f"the base localized there", flush=True)
            report = whereabouts(bus, clock, args.home)
        finally:
            resets.close()
            base.close()
    print("\n".join(describe(report)))
    return 0
