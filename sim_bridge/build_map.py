"""Builds a home's occupancy map once, from its scene: `python -m sim_bridge.build_map --home default`.

The home is built in a PyBullet client of its own (no robot in it) and probed with rays:
- the laser layer: horizontal rays at the base laser's height along both axes, both ways, each
  ray restarted just past every surface it meets, so every surface the laser can see is marked
  (Bullet reports no hit for a ray that starts inside a body, so the restart skips through it);
- the obstacle layer: vertical rays down from the robot's height and up from the floor, so table
  tops and anything else the base could hit above or below the laser's plane are marked too;
  small enclosed holes (the insides of furniture) are filled.
The base service then uses the saved files only, and sees the world only through its laser.
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import pybullet as p
from skimage.morphology import remove_small_holes

from homes import map_file, site
from homes.occupancy import OccupancyMap
from pr2_description import BASE_LASER_FRAME
from sim_bridge import robot
from sim_bridge.world import Home

RESOLUTION_M = 0.05
MARGIN_M = 0.25
SUBSAMPLES = 4                  # laser rays per cell side: thin things (chair legs) still get hit
COLUMN_SUBSAMPLES = 2           # vertical rays per cell side: what they find (table tops) is large
ROBOT_HEIGHT_M = 1.6            # PR2 with the torso up; anything lower is in the way
FLOOR_CLEARANCE_M = 0.02        # below this is floor
ENCLOSED_HOLE_M2 = 0.5          # free pockets smaller than this are inside furniture
RESTART_STEP_M = 1e-3
MAX_SURFACES_PER_RAY = 64
BATCH = 8192


def laser_height() -> float:
    """Height of the base laser above the floor, from the robot's URDF."""
    client = p.connect(p.DIRECT)
    try:
        pr2 = robot.load_pr2(client, fixed_base=True)
        state = p.getLinkState(pr2.body_id, pr2.link_index[BASE_LASER_FRAME], physicsClientId=client)
        return float(state[4][2])
    finally:
        p.disconnect(client)


def _cast(client: int, starts: np.ndarray, ends: np.ndarray) -> list[tuple]:
    hits: list[tuple] = []
    for i in range(0, len(starts), BATCH):
        hits.extend(p.rayTestBatch(starts[i:i + BATCH].tolist(), ends[i:i + BATCH].tolist(),
                                   physicsClientId=client))
    return hits


def all_surfaces(client: int, starts: np.ndarray, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every point where the rays enter a body (not only the first) and the ray's direction there."""
    found: list[np.ndarray] = []
    along: list[np.ndarray] = []
    direction = ends - starts
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    for _ in range(MAX_SURFACES_PER_RAY):
        if not len(starts):
            break
        hits = _cast(client, starts, ends)
        hit = np.array([h[0] >= 0 for h in hits])
        if not hit.any():
            break
        points = np.array([h[3] for h in hits])[hit]
        found.append(points)
        along.append(direction[hit])
        starts, ends, direction = points + direction[hit] * RESTART_STEP_M, ends[hit], direction[hit]
    if not found:
        return np.zeros((0, 3)), np.zeros((0, 3))
    return np.concatenate(found), np.concatenate(along)


def _samples(origin: float, cells: int, resolution: float, per_cell: int) -> np.ndarray:
    offsets = (np.arange(per_cell) + 0.5) / per_cell
    return origin + (np.arange(cells)[:, None] + offsets[None, :]).ravel() * resolution


def build(home_name: str = "default", resolution: float = RESOLUTION_M) -> OccupancyMap:
    height = laser_height()
    client = p.connect(p.DIRECT)
    try:
        home = Home(client, home_name)
        p.performCollisionDetection(physicsClientId=client)  # rays see bodies at their placed bounds
        size = list(home.floor_spec.size)
        center = list(home.floor_spec.center or [size[0] / 2, size[1] / 2])
        lo = [math.floor((c - s / 2 - MARGIN_M) / resolution) * resolution for c, s in zip(center, size)]
        hi = [math.ceil((c + s / 2 + MARGIN_M) / resolution) * resolution for c, s in zip(center, size)]
        cols, rows = (int(round((h - l) / resolution)) for l, h in zip(lo, hi))
        grid = OccupancyMap(resolution, (lo[0], lo[1]), np.zeros((rows, cols), bool),
                            np.zeros((rows, cols), bool), np.zeros((rows, cols), bool), height)
        xs, ys = _samples(lo[0], cols, resolution, SUBSAMPLES), _samples(lo[1], rows, resolution, SUBSAMPLES)

        # The laser layer: horizontal rays across the whole map along x and y, both ways.
        rays = []
        for y in ys:
            rays += [((lo[0] - 1, y), (hi[0] + 1, y)), ((hi[0] + 1, y), (lo[0] - 1, y))]
        for x in xs:
            rays += [((x, lo[1] - 1), (x, hi[1] + 1)), ((x, hi[1] + 1), (x, lo[1] - 1))]
        ends2d = np.array(rays, dtype=float)
        z = np.full((len(rays), 1), height)
        surfaces, along = all_surfaces(client, np.hstack([ends2d[:, 0], z]), np.hstack([ends2d[:, 1], z]))
        # The cell half a cell beyond the hit: the free/solid boundary then lies on the cell edge
        # nearest the surface (within half a cell), not always on the edge in front of it.
        _mark(grid, grid.laser, (surfaces + along * resolution / 2)[:, :2])

        # The obstacle layer: vertical rays on the same sub-cell lattice, down and up.
        gx, gy = np.meshgrid(_samples(lo[0], cols, resolution, COLUMN_SUBSAMPLES),
                             _samples(lo[1], rows, resolution, COLUMN_SUBSAMPLES))
        column = np.stack([gx.ravel(), gy.ravel()], axis=1)
        top = np.hstack([column, np.full((len(column), 1), ROBOT_HEIGHT_M)])
        bottom = np.hstack([column, np.full((len(column), 1), FLOOR_CLEARANCE_M)])
        floor_up = np.hstack([column, np.full((len(column), 1), 0.005)])
        for starts, ends in ((top, bottom), (floor_up, top)):
            hits = _cast(client, starts, ends)
            hit = np.array([h[0] >= 0 for h in hits])
            _mark(grid, grid.obstacle, column[hit])
        grid.obstacle |= grid.laser
        grid.obstacle[:] = remove_small_holes(grid.obstacle, max_size=int(ENCLOSED_HOLE_M2 / resolution ** 2))

        centres = grid.to_world(np.stack(np.indices(grid.shape), axis=-1))
        in_floor = ((np.abs(centres[..., 0] - center[0]) <= size[0] / 2)
                    & (np.abs(centres[..., 1] - center[1]) <= size[1] / 2))
        grid.known[:] = in_floor | grid.obstacle
        grid.start_pose = site(home_name).start_pose(None, "the home's default start")
        return grid
    finally:
        p.disconnect(client)


def _mark(grid: OccupancyMap, layer: np.ndarray, points: np.ndarray) -> None:
    cells = grid.to_cell(points)
    cells = cells[grid.inside(cells)]
    layer[cells[:, 0], cells[:, 1]] = True


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--home", default="default", help="home name (sim_bridge/worlds/NAME, written to homes/NAME)")
    parser.add_argument("--resolution", type=float, default=RESOLUTION_M, help="cell size (m)")
    parser.add_argument("--out", type=Path, default=None, help="map YAML (default: the home's map.yaml)")
    args = parser.parse_args(argv)
    grid = build(args.home, args.resolution)
    out = args.out or map_file(args.home)
    grid.save(out, comment=f"Occupancy map of home '{args.home}', sliced at the base laser's height "
                           f"({grid.laser_height:.3f} m).\n"
                           f"Generated by `python -m sim_bridge.build_map --home {args.home}`: do not edit.")
    rows, cols = grid.shape
    print(f"wrote {out} and {out.with_suffix('.png').name}: {cols} x {rows} cells of {grid.resolution:g} m, "
          f"{int(grid.laser.sum())} laser cells, {int(grid.obstacle.sum())} obstacle cells")


if __name__ == "__main__":
    main()
