"""Site data: the homes the robot serves, apart from any simulator.

A home's folder here holds what a robot in that home is configured with: its occupancy map
(`map.yaml` + `map.png`, map_server's format), its rooms and where it may be parked or started
(`site.yaml`), and the deployments it ships with (`deployments.yaml`). The simulated world of
the same home (walls, mechanisms, people) is sim_bridge's; it is only one user of these files.
"""
from __future__ import annotations

import difflib
import math
from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field, field_validator

from rosco import schema
from rosco.errors import UserError
from rosco.schema import FiniteFloat, StrictModel
from rosco.yamlfile import load

HOMES_DIR = Path(__file__).resolve().parent
SITE_FILE, MAP_FILE, DEPLOYMENTS_FILE = "site.yaml", "map.yaml", "deployments.yaml"
Xyz = Annotated[list[FiniteFloat], Field(min_length=3, max_length=3)]
Rectangle = Annotated[list[FiniteFloat], Field(min_length=4, max_length=4)]


class SiteFileError(UserError):
    """A home that cannot be found; the message lists the known ones."""


class NamedPose(StrictModel):
    """A parking pose on the map: xyz in metres, rpy in degrees, an optional head pan/tilt."""

    xyz: Xyz = Field(description="the position [x, y, z] in metres on the map")
    rpy_deg: Xyz = Field([0.0, 0.0, 0.0], description="roll, pitch, yaw [r, p, y] in degrees")
    head_deg: Annotated[list[FiniteFloat], Field(min_length=2, max_length=2)] | None = Field(
        None, description="the head's [pan, tilt] in degrees (positive tilt looks down)")

    @property
    def xy_yaw(self) -> tuple[float, float, float]:
        return self.xyz[0], self.xyz[1], math.radians(self.rpy_deg[2])


class RobotStart(StrictModel):
    default: NamedPose = Field(NamedPose(xyz=[0.0, 0.0, 0.0]), description="where the robot starts by default")
    poses: dict[str, NamedPose] = Field(default_factory=dict, description="named parking poses, by name")
    regions: dict[str, Rectangle] = Field(
        default_factory=dict, description="rectangles [x0, y0, x1, y1] (m) random starts are drawn in, by room")


class Site(StrictModel):
    """site.yaml: the rooms, where the robot may be parked (named poses) and where random starts are drawn."""

    format: Literal[1] = Field(description="the file format: 1")
    name: str = Field(description="the home's name")
    rooms: dict[str, Rectangle] = Field(
        default_factory=dict, description="the floor plan: each room's rectangle [x0, y0, x1, y1] (m) on the map")
    robot_start: RobotStart = RobotStart()

    @field_validator("rooms")
    @classmethod
    def _ordered(cls, rooms: dict[str, list[float]]) -> dict[str, list[float]]:
        for name, (x0, y0, x1, y1) in rooms.items():
            if not (x0 < x1 and y0 < y1):
                raise ValueError(f"room '{name}': give [x0, y0, x1, y1] with x0 < x1 and y0 < y1")
        return rooms

    def room_at(self, x: float, y: float) -> str | None:
        """The room whose rectangle holds (x, y) on the map (the first, on a shared wall); None outside all."""
        return next((name for name, (x0, y0, x1, y1) in self.rooms.items() if x0 <= x <= x1 and y0 <= y <= y1),
                    None)

    def start_pose(self, text: str | None, given_as: str) -> tuple[float, float, float]:
        """(x, y, yaw rad) of the default (text None), a named pose, or "x,y,yaw_deg".

        The simulator and the base both read a start pose so (from --start-pose or
        $ROSCO_START_POSE); `given_as` is how the user gave it, for the error.
        """
        named = self.robot_start.poses
        if text is None:
            return self.robot_start.default.xy_yaw
        if text in named:
            return named[text].xy_yaw
        try:
            x, y, yaw_deg = (float(v) for v in text.split(","))
        except ValueError:
            close = difflib.get_close_matches(text, list(named), n=3, cutoff=0.5)
            hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else ""
            raise UserError(f"{given_as}: give x,y,yaw_deg (e.g. 2.5,2.0,90) or a pose of home "
                            f"'{self.name}': {', '.join(sorted(named)) or 'it names none'}{hint}") from None
        if not all(map(math.isfinite, (x, y, yaw_deg))):
            raise UserError(f"{given_as}: x, y and yaw_deg must be finite numbers")
        return x, y, math.radians(yaw_deg)


def home_folder(name: str) -> Path:
    """The site folder of a home named `name`; a clear error listing the known homes."""
    folder = HOMES_DIR / name
    if "/" in name or name.startswith(".") or not (folder / SITE_FILE).is_file():
        known = sorted(d.name for d in HOMES_DIR.iterdir() if (d / SITE_FILE).is_file())
        raise SiteFileError(f"no home named '{name}'; known homes: {', '.join(known)}")
    return folder


def load_site(path: Path) -> Site:
    """A site.yaml, checked: every problem names the file, the line and the field."""
    return schema.validate(Site, load(path, expect="a home's site: format, name, robot_start"), path)


def site(name: str) -> Site:
    return load_site(home_folder(name) / SITE_FILE)


def map_file(name: str) -> Path:
    """The home's occupancy map (map_server YAML; its PNG beside it)."""
    return home_folder(name) / MAP_FILE


def deployments_seed(name: str) -> Path:
    """The deployments a home ships with, imported into its store on first use."""
    return home_folder(name) / DEPLOYMENTS_FILE
