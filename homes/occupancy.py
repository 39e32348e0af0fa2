"""The occupancy map of a home: a 2D grid saved as PNG + YAML, as ROS's map_server reads it.

One grayscale image carries two layers, both "occupied" to map_server (p = (255 - v) / 255 above
occupied_thresh): black (0) cells hold a surface the base laser sees at its height; dark grey
(64) cells hold an obstacle the laser cannot see (a table top, the inside of a cabinet) but the
planner must avoid. White (254) is free floor; 205 is unknown (outside the home). The YAML adds
to map_server's fields the laser height the map was sliced at and the home's default start pose,
so the base service needs nothing but these two files.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import cv2
import numpy as np
import yaml
from pydantic import Field
from scipy import ndimage

from rosco import schema
from rosco.errors import UserError
from rosco.schema import FiniteFloat, StrictModel
from rosco.yamlfile import load

LASER_VALUE, HIDDEN_VALUE, FREE_VALUE, UNKNOWN_VALUE = 0, 64, 254, 205
OCCUPIED_THRESH, FREE_THRESH = 0.65, 0.196


class MapFileError(UserError):
    """A map file that cannot be read; the message names the file and the field."""


@dataclass
class OccupancyMap:
    """Cells [row = y index from the bottom, col = x index]; origin is the lower-left corner."""

    resolution: float
    origin: tuple[float, float]
    laser: np.ndarray       # bool: a surface the laser sees
    obstacle: np.ndarray    # bool: anything the base must not overlap (includes `laser`)
    known: np.ndarray       # bool: inside the mapped home
    laser_height: float = 0.0
    start_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def shape(self) -> tuple[int, int]:
        return self.laser.shape

    def to_cell(self, xy: np.ndarray) -> np.ndarray:
        """World points (..., 2) -> integer (row, col) (may lie outside the grid)."""
        xy = np.asarray(xy, dtype=float)
        col = np.floor((xy[..., 0] - self.origin[0]) / self.resolution).astype(int)
        row = np.floor((xy[..., 1] - self.origin[1]) / self.resolution).astype(int)
        return np.stack([row, col], axis=-1)

    def to_world(self, cells: np.ndarray) -> np.ndarray:
        """(row, col) cells (..., 2) -> world points of the cell centres."""
        cells = np.asarray(cells, dtype=float)
        x = self.origin[0] + (cells[..., 1] + 0.5) * self.resolution
        y = self.origin[1] + (cells[..., 0] + 0.5) * self.resolution
        return np.stack([x, y], axis=-1)

    def inside(self, cells: np.ndarray) -> np.ndarray:
        cells = np.asarray(cells)
        return ((cells[..., 0] >= 0) & (cells[..., 0] < self.shape[0])
                & (cells[..., 1] >= 0) & (cells[..., 1] < self.shape[1]))

    def blocked(self) -> np.ndarray:
        """What the planner treats as solid: obstacles and everything outside the home."""
        return self.obstacle | ~self.known

    def clearance(self, x: float, y: float) -> float:
        """Metres from (x, y) to the nearest blocked cell (0 in one, or off the map): whether a
        base of that half-width fits there."""
        cell = self.to_cell(np.array([x, y]))
        blocked = self.blocked()
        if not self.inside(cell) or blocked[cell[0], cell[1]]:
            return 0.0
        rows, cols = np.nonzero(blocked)
        if not len(rows):
            return float("inf")
        centres = self.to_world(np.stack([rows, cols], axis=1))
        # To the nearest edge of a blocked cell, not its centre.
        gaps = np.maximum(np.abs(centres - np.array([x, y])) - self.resolution / 2, 0.0)
        return float(np.min(np.hypot(gaps[:, 0], gaps[:, 1])))

    def laser_free(self, min_area_m2: float = 0.5) -> np.ndarray:
        """Where the laser's beams can travel: the rooms, not the outside or the insides of things.

        The laser layer marks surfaces; the space they enclose is solid if it is outside the home
        (touches the map's border) or small (the inside of a cabinet or a wall).
        """
        labels, count = ndimage.label(~self.laser)
        border = set(np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]])))
        sizes = ndimage.sum_labels(np.ones_like(labels), labels, index=np.arange(count + 1))
        keep = [k for k in range(1, count + 1)
                if k not in border and sizes[k] * self.resolution ** 2 >= min_area_m2]
        return np.isin(labels, keep)

    def signed_distance(self) -> np.ndarray:
        """Metres from each cell centre to the nearest surface the laser sees; negative inside solids.

        The half-cell shift puts the zero crossing on the boundary between a free and a solid
        cell, where the surface really is, so interpolation is not biased into walls; distances
        keep growing inside thick solids, so a scan that slid into one is pushed back out.
        """
        free = self.laser_free()
        outside = ndimage.distance_transform_edt(free) * self.resolution
        inside = ndimage.distance_transform_edt(~free) * self.resolution
        return np.where(free, outside, -inside) + np.where(free, -0.5, 0.5) * self.resolution

    # -- files ----------------------------------------------------------------
    def save(self, yaml_path: Path, comment: str = "") -> None:
        """Writes the PNG and the YAML, each to a temporary file renamed over the old one, so a
        reader (or a crash) never sees half a map."""
        yaml_path = Path(yaml_path)
        image_path = yaml_path.with_suffix(".png")
        image = np.full(self.shape, UNKNOWN_VALUE, np.uint8)
        image[self.known] = FREE_VALUE
        image[self.obstacle] = HIDDEN_VALUE
        image[self.laser] = LASER_VALUE
        ok, png = cv2.imencode(".png", np.flipud(image))
        if not ok:
            raise MapFileError(f"cannot encode the map image for {image_path}")
        meta = {
            "image": image_path.name,
            "resolution": float(self.resolution),
            "origin": [float(self.origin[0]), float(self.origin[1]), 0.0],
            "negate": 0,
            "occupied_thresh": OCCUPIED_THRESH,
            "free_thresh": FREE_THRESH,
            "laser_height": round(float(self.laser_height), 4),
            "laser_value": LASER_VALUE,
            "hidden_obstacle_value": HIDDEN_VALUE,
            "start_pose": [round(float(v), 4) for v in self.start_pose],
        }
        header = "".join(f"# {line}\n" for line in comment.splitlines())
        _replace(image_path, png.tobytes())
        _replace(yaml_path, (header + yaml.safe_dump(meta, sort_keys=False)).encode())

    @classmethod
    def load(cls, yaml_path: Path) -> "OccupancyMap":
        yaml_path = Path(yaml_path)
        meta = schema.validate(MapFile, load(yaml_path, expect="a map_server map: image, resolution, origin"),
                               yaml_path)
        image_path = yaml_path.parent / meta.image
        image = cv2.imread(str(image_path), cv2.IMREAD_GRAYSCALE)
        if image is None:
            raise MapFileError(f"{yaml_path}: field 'image': cannot read {image_path}; give a PNG beside the YAML")
        image = np.flipud(image).astype(np.int32)
        if meta.negate:
            image = 255 - image
        p_occupied = (255 - image) / 255.0
        occupied = p_occupied > meta.occupied_thresh
        free = p_occupied < meta.free_thresh
        laser = image == meta.laser_value
        return cls(meta.resolution, (meta.origin[0], meta.origin[1]), laser, occupied, occupied | free,
                   meta.laser_height, tuple(meta.start_pose))


class MapFile(StrictModel):
    """map_server's YAML, plus the laser height it was sliced at and the home's default start."""

    image: str = Field(description="the PNG file beside this YAML")
    resolution: float = Field(gt=0, description="the cell size in metres")
    origin: list[FiniteFloat] = Field(min_length=3, max_length=3, description="[x, y, yaw] of the lower-left cell")
    negate: Literal[0, 1] = 0
    occupied_thresh: float = Field(OCCUPIED_THRESH, ge=0, le=1)
    free_thresh: float = Field(FREE_THRESH, ge=0, le=1)
    laser_height: float = Field(0.0, ge=0, description="the height (m) the laser layer was sliced at")
    laser_value: int = Field(LASER_VALUE, ge=0, le=255)
    hidden_obstacle_value: int = Field(HIDDEN_VALUE, ge=0, le=255)
    start_pose: list[FiniteFloat] = Field([0.0, 0.0, 0.0], min_length=3, max_length=3,
                                          description="the default start [x, y, yaw rad] on the map")


def _replace(path: Path, data: bytes) -> None:
    temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(temporary, "wb") as out:
            out.write(data)
            out.flush()
            os.fsync(out.fileno())
        os.replace(temporary, path)
    except OSError as err:
        temporary.unlink(missing_ok=True)
        raise MapFileError(f"cannot write {path}: {err.strerror}") from None
