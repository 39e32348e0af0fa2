"""`python -m services.base`: the base navigation process."""
from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

import numpy as np
import yaml

from rosco.errors import UserError
from rosco.process import ProcessContext
from services.base.occupancy import OccupancyMap, default_map_file
from services.base.service import BaseService


def named_start_pose(home: str, text: str) -> tuple[float, float, float]:
    """x, y (m), yaw (deg) of `text`: a pose the home names (robot_start.poses) or "x,y,yaw_deg",
    as the simulator reads $ROSCO_START_POSE: the user tells the base where they parked it."""
    from sim_bridge.world import HOMES_DIR

    named = (yaml.safe_load((HOMES_DIR / home / "home.yaml").read_text()) or {}).get("robot_start", {}).get("poses", {})
    if text in named:
        xyz, rpy = named[text]["xyz"], named[text].get("rpy_deg", [0, 0, 0])
        return float(xyz[0]), float(xyz[1]), float(rpy[2])
    try:
        x, y, yaw_deg = (float(v) for v in text.split(","))
    except ValueError:
        raise UserError(f"ROSCO_START_POSE={text!r}: give x,y,yaw_deg or a pose of home '{home}': "
                        f"{', '.join(sorted(named)) or 'it names none'}") from None
    return x, y, yaw_deg


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="Base navigation: localization, navigate, navigate_refined")
    parser.add_argument("--home", default="default", help="home whose map to use (sim_bridge/homes/<home>/map.yaml)")
    parser.add_argument("--map", type=Path, default=None, help="a map YAML instead of the home's")
    parser.add_argument("--initial-pose", type=float, nargs=3, metavar=("X", "Y", "YAW_DEG"), default=None,
                        help="where odometry started on the map (default: $ROSCO_START_POSE, the pose "
                             "the robot was parked at, else the map's start pose)")
    args = parser.parse_args(argv)
    if args.initial_pose is None and os.environ.get("ROSCO_START_POSE"):
        try:
            args.initial_pose = named_start_pose(args.home, os.environ["ROSCO_START_POSE"])
        except UserError as err:
            print(f"base: error: {err}", file=sys.stderr)
            sys.exit(2)
    ctx = ProcessContext("base")
    grid = OccupancyMap.load(args.map or default_map_file(args.home))
    if args.initial_pose is not None:
        x, y, yaw_deg = args.initial_pose
        start = np.array([x, y, math.radians(yaw_deg)])
    else:
        start = np.array(grid.start_pose)
    try:
        BaseService(ctx, grid, start).run()
    finally:
        ctx.close()


if __name__ == "__main__":
    main()
