"""Global planning: an inflated costmap of the PR2's footprint and A* over its cells.

As move_base's inflation layer: cells closer to an obstacle than the footprint's inscribed
radius plus padding are lethal for the base's centre; beyond that a cost falls off
exponentially, so paths keep to the middle of doorways and rooms, where the square base can
also turn. Obstacles come from the map and from the laser (unmapped things marked while
driving).
"""
from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from homes.occupancy import OccupancyMap

# docs/pr2.md §Navigation: navigation footprint (base_footprint frame) and padding.
FOOTPRINT = np.array([(-0.325, -0.325), (-0.325, 0.325), (0.325, 0.325), (0.46, 0.0), (0.325, -0.325)])
FOOTPRINT_PADDING_M = 0.015
INSCRIBED_RADIUS_M = 0.325
CIRCUMSCRIBED_RADIUS_M = float(np.max(np.hypot(FOOTPRINT[:, 0], FOOTPRINT[:, 1])))
LETHAL_RADIUS_M = INSCRIBED_RADIUS_M + FOOTPRINT_PADDING_M
INFLATION_RADIUS_M = 1.0
COST_SCALING = 6.0           # per metre beyond the lethal radius (move_base's cost_scaling_factor)
COST_WEIGHT = 4.0            # how much a fully inflated cell costs relative to its length
START_ESCAPE_M = 0.25        # a start inside the lethal zone may leave it through this much of it

_STEPS = [(dr, dc, math.hypot(dr, dc)) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if dr or dc]


@dataclass
class Plan:
    points: np.ndarray        # (N, 2) world, start to goal
    length_m: float


class Costmap:
    """Lethal cells and the inflation cost of one set of obstacles."""

    def __init__(self, grid: OccupancyMap, extra_obstacles: np.ndarray | None = None) -> None:
        self.grid = grid
        blocked = grid.blocked()
        if extra_obstacles is not None:
            blocked = blocked | extra_obstacles
        # Clearance from a cell centre to the nearest obstacle's edge (half a cell nearer than its centre).
        self.clearance = np.maximum(ndimage.distance_transform_edt(~blocked) * grid.resolution
                                    - grid.resolution / 2, 0.0)
        self.lethal = self.clearance < LETHAL_RADIUS_M
        beyond = self.clearance - LETHAL_RADIUS_M
        self.cost = np.where(self.lethal, math.inf,
                             np.where(beyond < INFLATION_RADIUS_M, np.exp(-COST_SCALING * beyond), 0.0))

    def clearance_at(self, xy: np.ndarray) -> float:
        cell = self.grid.to_cell(np.asarray(xy, float))
        if not self.grid.inside(cell):
            return 0.0
        return float(self.clearance[cell[0], cell[1]])

    def goal_problem(self, goal_xy: np.ndarray) -> str | None:
        """Why the base cannot stand at `goal_xy`, if it cannot."""
        cell = self.grid.to_cell(np.asarray(goal_xy[:2], float))
        where = f"({goal_xy[0]:.2f}, {goal_xy[1]:.2f})"
        if not self.grid.inside(cell):
            return f"the goal {where} is outside the map"
        if self.lethal[cell[0], cell[1]]:
            return (f"the goal {where} is too close to an obstacle for the base "
                    f"({self.clearance[cell[0], cell[1]]:.2f} m clear, it needs {LETHAL_RADIUS_M:.2f} m)")
        return None

    def plan(self, start_xy: np.ndarray, goal_xy: np.ndarray) -> Plan | str:
        """A path, or the reason there is none."""
        grid = self.grid
        start, goal = (tuple(int(v) for v in grid.to_cell(np.asarray(p[:2], float))) for p in (start_xy, goal_xy))
        problem = self.goal_problem(goal_xy)
        if problem:
            return problem
        if not grid.inside(np.array(start)):
            return "the robot is outside the map: is it localized?"
        escape = self._escape_zone(start)
        came_from = self._astar(start, goal, escape)
        if came_from is None:
            return "no collision-free path on the map from the robot to the goal"
        cells = [goal]
        while cells[-1] != start:
            cells.append(came_from[cells[-1]])
        cells.reverse()
        points = grid.to_world(np.array(cells))
        points[0], points[-1] = start_xy[:2], goal_xy[:2]
        return Plan(points, float(np.sum(np.hypot(*np.diff(points, axis=0).T))))

    def _escape_zone(self, start: tuple[int, int]) -> np.ndarray | None:
        """Lethal cells near a start inside the lethal zone, which the path may cross to leave it."""
        if not self.lethal[start]:
            return None
        radius = int(math.ceil(START_ESCAPE_M / self.grid.resolution))
        zone = np.zeros_like(self.lethal)
        r0, c0 = max(start[0] - radius, 0), max(start[1] - radius, 0)
        zone[r0:start[0] + radius + 1, c0:start[1] + radius + 1] = True
        # Never through a cell the base's inscribed circle cannot hold at all.
        return zone & self.lethal & (self.clearance >= INSCRIBED_RADIUS_M - 0.1)

    def _astar(self, start: tuple[int, int], goal: tuple[int, int],
               escape: np.ndarray | None) -> dict | None:
        rows, cols = self.lethal.shape
        cost, lethal = self.cost, self.lethal
        g = {start: 0.0}
        came_from: dict[tuple[int, int], tuple[int, int]] = {}
        frontier = [(0.0, start)]
        closed = set()

        def h(cell: tuple[int, int]) -> float:
            return math.hypot(cell[0] - goal[0], cell[1] - goal[1])

        while frontier:
            _, cell = heapq.heappop(frontier)
            if cell == goal:
                return came_from
            if cell in closed:
                continue
            closed.add(cell)
            base = g[cell]
            for dr, dc, length in _STEPS:
                nxt = (cell[0] + dr, cell[1] + dc)
                if not (0 <= nxt[0] < rows and 0 <= nxt[1] < cols) or nxt in closed:
                    continue
                if lethal[nxt]:
                    if escape is None or not escape[nxt]:
                        continue
                    step = length * (1.0 + 4 * COST_WEIGHT)
                else:
                    step = length * (1.0 + COST_WEIGHT * cost[nxt])
                candidate = base + step
                if candidate < g.get(nxt, math.inf):
                    g[nxt] = candidate
                    came_from[nxt] = cell
                    heapq.heappush(frontier, (candidate + h(nxt), nxt))
        return None
