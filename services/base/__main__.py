"""`python -m services.base`: the base navigation process."""
from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

import numpy as np

from homes import HOMES_DIR, map_file, site
from homes.occupancy import OccupancyMap
from rosco.errors import UserError
from rosco.process import ProcessContext
from services.base.service import BaseService


def named_start_pose(home: str, text: str) -> tuple[float, float, float]:
    """x, y (m), yaw (deg) of `text`, read as the simulator reads $ROSCO_START_POSE: the user
    tells the base where they parked the robot."""
    x, y, yaw = site(home).start_pose(text, f"ROSCO_START_POSE={text!r}")
    return x, y, math.degrees(yaw)


def find_map(given: Path) -> Path:
    """A map path as given, else relative to the homes folder: launch files name maps portably."""
    if given.is_absolute() or given.exists():
        return given
    in_homes = HOMES_DIR / given
    return in_homes if in_homes.exists() else given


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="Base navigation: localization, navigate, navigate_refined")
    parser.add_argument("--home", default="default",
                        help="the home served: its site data (homes/<home>/: named poses, map.yaml)")
    parser.add_argument("--map", type=Path, default=None,
                        help="the occupancy map: a map_server YAML (its PNG beside it), as a path or relative to "
                             "the homes folder (default/map.yaml); default: the home's")
    parser.add_argument("--initial-pose", type=float, nargs=3, metavar=("X", "Y", "YAW_DEG"), default=None,
                        help="where odometry started on the map (default: $ROSCO_START_POSE, the pose "
                             "the robot was parked at, else the map's start pose)")
    args = parser.parse_args(argv)
    try:
        if args.initial_pose is None and os.environ.get("ROSCO_START_POSE"):
            args.initial_pose = named_start_pose(args.home, os.environ["ROSCO_START_POSE"])
        grid = OccupancyMap.load(find_map(args.map) if args.map else map_file(args.home))
    except UserError as err:
        print(f"base: error: {err}", file=sys.stderr)
        sys.exit(2)
    ctx = ProcessContext("base")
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
