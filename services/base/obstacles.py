"""Unmapped obstacles, as the laser sees them while the base drives.

Like a costmap's obstacle layer: a beam's end cell is marked when no mapped obstacle explains
it, and every cell the beam crossed before it is cleared (ray tracing with skimage.draw), so a
person who walks away or a door that closes stops blocking plans.
"""
from __future__ import annotations

import threading

import numpy as np
from scipy import ndimage
from skimage.draw import line

from homes.occupancy import OccupancyMap

EXPLAINED_M = 0.10      # a return this close to a mapped obstacle is the map's
MARK_RANGE_M = 3.0      # farther returns are not marked (their angle error is too large)
CLEAR_RANGE_M = 4.0


class ObstacleLayer:
    """Thread-safe grid of unmapped obstacles, on the map's cells."""

    def __init__(self, grid: OccupancyMap) -> None:
        self.grid = grid
        self.marked = np.zeros(grid.shape, bool)
        clearance = ndimage.distance_transform_edt(~grid.blocked()) * grid.resolution
        self._explained = clearance <= EXPLAINED_M
        self._lock = threading.Lock()

    def update(self, origin: np.ndarray, angles: np.ndarray, ranges: np.ndarray) -> None:
        """One scan: the laser at `origin` (x, y, yaw in the map), beams at `angles` (laser frame)."""
        returned = np.isfinite(ranges) & (ranges < CLEAR_RANGE_M)
        marks = returned & (ranges < MARK_RANGE_M)
        reach = np.where(returned, ranges, CLEAR_RANGE_M)
        heading = origin[2] + angles
        ends = origin[:2] + np.stack([np.cos(heading), np.sin(heading)], axis=1) * reach[:, None]
        start = self.grid.to_cell(origin[:2])
        cells = self.grid.to_cell(ends)
        rows, cols = self.grid.shape
        with self._lock:
            for (r1, c1), hit, mark in zip(cells, returned, marks):
                rr, cc = line(start[0], start[1], r1, c1)
                inside = (rr >= 0) & (rr < rows) & (cc >= 0) & (cc < cols)
                rr, cc = rr[inside], cc[inside]
                if not len(rr):
                    continue
                if not (hit and rr[-1] == r1 and cc[-1] == c1):
                    self.marked[rr, cc] = False          # nothing within reach along this beam
                    continue
                self.marked[rr[:-1], cc[:-1]] = False
                if mark and not self._explained[r1, c1]:
                    self.marked[r1, c1] = True

    def clear(self) -> None:
        with self._lock:
            self.marked[:] = False

    def snapshot(self) -> np.ndarray:
        with self._lock:
            return self.marked.copy()
