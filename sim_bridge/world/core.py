"""Building a home from its checked files, the mechanism registry, and the per-step update of
every mechanism."""
from __future__ import annotations

import importlib
import math
import pkgutil
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import pybullet as p

from homes import SITE_FILE, Site, load_site, site
from rosco.schema import StrictModel
from sim_bridge.world.files import Declaration, FloorSpec, HomeFileError, PoseSpec, WallSpec, read_world

WORLDS_DIR = Path(__file__).resolve().parents[1] / "worlds"


@dataclass(frozen=True)
class Pose:
    """A position (m) and orientation (quaternion x, y, z, w) in the world frame."""

    xyz: tuple[float, float, float]
    quat: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)

    @classmethod
    def from_spec(cls, spec: PoseSpec) -> "Pose":
        """{xyz: [x, y, z], rpy_deg: [r, p, y]} as written in home files (angles in degrees)."""
        rpy = [math.radians(v) for v in spec.rpy_deg]
        return cls(tuple(spec.xyz), tuple(p.getQuaternionFromEuler(rpy)))

    def compose(self, local: "Pose") -> "Pose":
        """This pose followed by `local` expressed in this pose's frame."""
        xyz, quat = p.multiplyTransforms(self.xyz, self.quat, local.xyz, local.quat)
        return Pose(tuple(xyz), tuple(quat))

    @property
    def yaw(self) -> float:
        return p.getEulerFromQuaternion(self.quat)[2]


@dataclass
class Room:
    name: str
    bounds: tuple[float, float, float, float]  # x_min, y_min, x_max, y_max
    light_on: bool = True  # the ceiling light's state at start; switches change it
    lamps: dict[str, bool] = field(default_factory=dict)   # its other lamps (a switch's `lamp`), on or off

    def contains(self, x: float, y: float) -> bool:
        x0, y0, x1, y1 = self.bounds
        return x0 <= x <= x1 and y0 <= y <= y1


@dataclass
class MechanismContext:
    """What a mechanism may use while it builds and runs: the physics client and the home."""

    client: int
    home: "Home"
    rng: np.random.Generator


class Mechanism(ABC):
    """One thing in the home (a drawer chest, a switch, a person...), built from its entry.

    Subclasses set `kind` and declare their parameters in `Params` (a StrictModel next to the
    class: types, units and defaults in its fields, ranges in constraints and validators, which
    get the home's `rooms` and the mechanisms `declared` before in `info.context`); the entry's
    params arrive checked, as that model, in `self.params`. They build their bodies in
    `build()`, apply their own physics each step in `update(dt)` (latches, detents, people's
    behaviour) and report `state()` as ground truth, for evaluation and tests only.
    """

    kind: ClassVar[str]
    Params: ClassVar[type[StrictModel]]

    def __init__(self, ctx: MechanismContext, name: str, pose: Pose, params: StrictModel) -> None:
        self.ctx, self.name, self.pose, self.params = ctx, name, pose, params
        self.bodies: list[int] = []

    @abstractmethod
    def build(self) -> None: ...

    def update(self, dt: float) -> None:
        """Called after every physics step."""

    def state(self) -> dict[str, Any]:
        """Ground truth of this mechanism (e.g. {"extension_m": 0.12}); never for behaviors."""
        return {}


_KINDS: dict[str, type[Mechanism]] = {}


def register(cls: type[Mechanism]) -> type[Mechanism]:
    """Class decorator: makes a mechanism kind available to home files."""
    if not (isinstance(getattr(cls, "Params", None), type) and issubclass(cls.Params, StrictModel)):
        raise TypeError(f"mechanism kind '{cls.kind}' declares no Params model")
    if cls.kind in _KINDS and _KINDS[cls.kind] is not cls:
        raise RuntimeError(f"mechanism kind '{cls.kind}' registered twice")
    _KINDS[cls.kind] = cls
    return cls


def mechanism_kinds() -> dict[str, type[Mechanism]]:
    """Every registered kind; importing sim_bridge.mechanisms registers the built-in ones."""
    import sim_bridge.mechanisms as package

    for info in pkgutil.iter_modules(package.__path__):
        importlib.import_module(f"{package.__name__}.{info.name}")
    return dict(_KINDS)


class Home:
    """A home built in a PyBullet client from `worlds/<name>/home.yaml`.

    Its site data (homes.Site: named and default start poses, start regions) is the home's of
    the same name, or, for a home.yaml given by path, the site.yaml beside it if there is one.
    """

    def __init__(self, client: int, name_or_path: str | Path = "default", seed: int = 0) -> None:
        self.client = client
        self.file = _home_file(name_or_path)
        self.rng = np.random.default_rng(seed)
        world = read_world(self.file, mechanism_kinds())
        self.floor_spec = world.home.floor
        self.name = world.home.name or self.file.parent.name
        self.site = _site_of(name_or_path, self.file, self.name)
        self.rooms = [Room(r.name, tuple(r.bounds), r.light_on) for r in world.home.rooms]
        self.mechanisms: dict[str, Mechanism] = {}
        # Bodies a gripper may grasp and carry (and a person may take), by body id.
        self.graspable: dict[int, str] = {}
        self._build_floor(world.home.floor)
        self.walls = [self._wall(wall) for wall in world.home.walls]
        for declaration in world.declarations:
            self._add(declaration)

    # -- building -------------------------------------------------------------
    def _add(self, declaration: Declaration) -> None:
        pose = Pose.from_spec(declaration.pose)
        if declaration.parent is not None:      # attached: placed relative to its parent
            pose = self.mechanisms[declaration.parent].pose.compose(pose)
        ctx = MechanismContext(self.client, self, self.rng)
        mech = declaration.kind(ctx, declaration.name, pose, declaration.params)
        mech.build()
        self.mechanisms[declaration.name] = mech

    def _build_floor(self, floor: FloorSpec) -> None:
        c = self.client
        sx, sy = floor.size
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[sx / 2, sy / 2, 0.05], physicsClientId=c)
        visual = p.createVisualShape(p.GEOM_BOX, halfExtents=[sx / 2, sy / 2, 0.05],
                                     rgbaColor=floor.rgba, physicsClientId=c)
        center = floor.center or [sx / 2, sy / 2]
        self.floor = p.createMultiBody(0, shape, visual, [center[0], center[1], -0.05], physicsClientId=c)

    def _wall(self, wall: WallSpec) -> int:
        (x0, y0), (x1, y1) = wall.from_, wall.to
        height, thickness = wall.height, wall.thickness
        length = math.hypot(x1 - x0, y1 - y0)
        half = [length / 2 + thickness / 2, thickness / 2, height / 2]
        c = self.client
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
        visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=wall.rgba, physicsClientId=c)
        yaw = math.atan2(y1 - y0, x1 - x0)
        return p.createMultiBody(0, shape, visual, [(x0 + x1) / 2, (y0 + y1) / 2, height / 2],
                                 p.getQuaternionFromEuler([0, 0, yaw]), physicsClientId=c)

    # -- running --------------------------------------------------------------
    def update(self, dt: float) -> None:
        for mech in self.mechanisms.values():
            mech.update(dt)

    def room_at(self, x: float, y: float) -> Room | None:
        return next((r for r in self.rooms if r.contains(x, y)), None)

    def room(self, name: str) -> Room:
        for room in self.rooms:
            if room.name == name:
                return room
        raise KeyError(f"home '{self.name}' has no room '{name}'")

    def ground_truth(self) -> dict[str, dict[str, Any]]:
        """Every mechanism's state and every room's light, for evaluation and tests only."""
        truth = {name: mech.state() for name, mech in self.mechanisms.items()}
        # A room's ceiling light under the room's name; its lamps as "room/lamp".
        truth["lights"] = {room.name: room.light_on for room in self.rooms} | {
            f"{room.name}/{lamp}": on for room in self.rooms for lamp, on in room.lamps.items()}
        return truth


def _site_of(name_or_path: str | Path, file: Path, name: str) -> Site:
    if Path(name_or_path).suffix not in (".yaml", ".yml"):
        return site(str(name_or_path))
    beside = file.parent / SITE_FILE
    return load_site(beside) if beside.is_file() else Site(format=1, name=name)


def _home_file(name_or_path: str | Path) -> Path:
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml"):
        if not path.is_file():
            raise HomeFileError([f"home file {path} does not exist; give the path of a home.yaml"])
        return path
    folder = WORLDS_DIR / str(name_or_path)
    if not (folder / "home.yaml").is_file():
        known = sorted(d.name for d in WORLDS_DIR.iterdir() if (d / "home.yaml").is_file())
        raise HomeFileError([f"no home named '{name_or_path}'; known homes: {', '.join(known)}"])
    return folder / "home.yaml"

