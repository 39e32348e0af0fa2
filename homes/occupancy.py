"""The occupancy map of a home: a 2D grid saved as PNG + YAML, as ROS's map_server reads it.

One grayscale image carries two layers, both "occupied" to map_server (p = (255 - v) / 255 above
occupied_thresh): black (0) cells hold a surface the base laser sees at its height; dark grey
(64) cells hold an obstacle the laser cannot see (a table top, the inside of a cabinet) but the
planner must avoid. White (254) is free floor; 205 is unknown (outside the home). The YAML adds
to map_server's fields the laser height the map was sliced at and the home's default start pose,
so the base service needs nothing but these two files.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import yaml
from scipy import ndimage

from rosco.errors import UserError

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
        yaml_path = Path(yaml_path)
        image_path = yaml_path.with_suffix(".png")
        image = np.full(self.shape, UNKNOWN_VALUE, np.uint8)
        image[self.known] = FREE_VALUE
        image[self.obstacle] = HIDDEN_VALUE
        image[self.laser] = LASER_VALUE
        if not cv2.imwrite(str(image_path), np.flipud(image)):
            raise MapFileError(f"cannot write {image_path}")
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
        yaml_path.write_text(header + yaml.safe_dump(meta, sort_keys=False))

    @classmethod
    def load(cls, yaml_path: Path) -> "OccupancyMap":
        yaml_path = Path(yaml_path)
        try:
            meta = yaml.safe_load(yaml_path.read_text())
        except (OSError, yaml.YAMLError) as err:
            raise MapFileError(f"cannot read map file {yaml_path}: {err}") from None
        if not isinstance(meta, dict):
            raise MapFileError(f"{yaml_path}: expected a mapping at the top level")
        for key in ("image", "resolution", "origin"):
            if key not in meta:
                raise MapFileError(f"{yaml_path}: missing field '{key}'")
        image_path = yaml_path.parent / meta["image"]
        image = cv2.imread(str(image_path), cv2.IMREAD_GRAYSCALE)
        if image is None:
            raise MapFileError(f"{yaml_path}: field 'image': cannot read {image_path}")
        image = np.flipud(image).astype(np.int32)
        if meta.get("negate", 0):
            image = 255 - image
        p_occupied = (255 - image) / 255.0
        occupied = p_occupied > float(meta.get("occupied_thresh", OCCUPIED_THRESH))
        free = p_occupied < float(meta.get("free_thresh", FREE_THRESH))
        laser = image == int(meta.get("laser_value", LASER_VALUE))
        start = meta.get("start_pose", [0.0, 0.0, 0.0])
        return cls(float(meta["resolution"]), (float(meta["origin"][0]), float(meta["origin"][1])),
                   laser, occupied, occupied | free, float(meta.get("laser_height", 0.0)),
                   (float(start[0]), float(start[1]), float(start[2])))

