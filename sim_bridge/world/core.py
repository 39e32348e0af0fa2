"""Home file loading, the mechanism registry, and the per-step update of every mechanism."""
from __future__ import annotations

import importlib
import math
import pkgutil
from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import pybullet as p
import yaml

from homes import SITE_FILE, Site, load_site, site
from rosco.errors import UserError

WORLDS_DIR = Path(__file__).resolve().parents[1] / "worlds"
HOME_FORMAT = 1
WALL_HEIGHT_M = 2.4
WALL_THICKNESS_M = 0.1


class HomeFileError(UserError):
    """A home file that cannot be built; the message names the file and the field."""


@dataclass(frozen=True)
class Pose:
    """A position (m) and orientation (quaternion x, y, z, w) in the world frame."""

    xyz: tuple[float, float, float]
    quat: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)

    @classmethod
    def from_spec(cls, spec: dict[str, Any] | None) -> "Pose":
        """{xyz: [x, y, z], rpy_deg: [r, p, y]} as written in home files (yaw in degrees)."""
        spec = spec or {}
        xyz = tuple(float(v) for v in spec.get("xyz", (0.0, 0.0, 0.0)))
        rpy = [math.radians(float(v)) for v in spec.get("rpy_deg", (0.0, 0.0, 0.0))]
        return cls(xyz, tuple(p.getQuaternionFromEuler(rpy)))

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
    light_on: bool = True  # the state at start; switches change it

    def contains(self, x: float, y: float) -> bool:
        x0, y0, x1, y1 = self.bounds
        return x0 <= x <= x1 and y0 <= y <= y1


@dataclass
class MechanismContext:
    """What a mechanism may use while it builds and runs: the physics client and the home."""

    client: int
    home: "Home"
    rng: np.random.Generator
    source: Path            # the file that declared it (for error messages)


class Mechanism(ABC):
    """One thing in the home (a drawer chest, a switch, a person...), built from its entry.

    Subclasses set `kind`, build their bodies in `build()`, apply their own physics each step
    in `update(dt)` (latches, detents, people's behaviour) and report `state()` as ground
    truth, for evaluation and tests only.
    """

    kind: ClassVar[str]

    def __init__(self, ctx: MechanismContext, name: str, pose: Pose, params: dict[str, Any]) -> None:
        self.ctx, self.name, self.pose, self.params = ctx, name, pose, params
        self.bodies: list[int] = []

    @abstractmethod
    def build(self) -> None: ...

    def update(self, dt: float) -> None:
        """Called after every physics step."""

    def state(self) -> dict[str, Any]:
        """Ground truth of this mechanism (e.g. {"extension_m": 0.12}); never for behaviors."""
        return {}

    def param(self, key: str, default: Any = None, kind: type = float) -> Any:
        """A parameter of the entry, converted, with an error naming the file and field."""
        if key not in self.params:
            if default is None:
                raise HomeFileError(f"{self.ctx.source}: mechanism '{self.name}': "
                                    f"missing field 'params.{key}'")
            return default
        try:
            return kind(self.params[key])
        except (TypeError, ValueError):
            raise HomeFileError(f"{self.ctx.source}: mechanism '{self.name}': field 'params.{key}' "
                                f"must be a {kind.__name__}, got {self.params[key]!r}") from None


_KINDS: dict[str, type[Mechanism]] = {}


def register(cls: type[Mechanism]) -> type[Mechanism]:
    """Class decorator: makes a mechanism kind available to home files."""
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
        self.spec = _load_yaml(self.file)
        if self.spec.get("format") != HOME_FORMAT:
            raise HomeFileError(f"{self.file}: field 'format' must be {HOME_FORMAT}, "
                                f"got {self.spec.get('format')!r}")
        self.name = str(self.spec.get("name", self.file.parent.name))
        self.site = _site_of(name_or_path, self.file, self.name)
        self.rooms = [Room(r["name"], tuple(float(v) for v in r["bounds"]), bool(r.get("light_on", True)))
                      for r in self.spec.get("rooms", [])]
        self.mechanisms: dict[str, Mechanism] = {}
        self.walls: list[int] = []
        # Bodies a gripper may grasp and carry (and a person may take), by body id.
        self.graspable: dict[int, str] = {}
        self._build_floor_and_walls()
        kinds = mechanism_kinds()
        for source, entry in self._entries():
            self._add(kinds, source, entry, parent=None)

    # -- building -------------------------------------------------------------
    def _entries(self) -> list[tuple[Path, dict[str, Any]]]:
        entries = [(self.file, e) for e in self.spec.get("mechanisms", [])]
        for include in self.spec.get("include", []):
            path = self.file.parent / include
            data = _load_yaml(path)
            entries += [(path, e) for e in data.get("mechanisms", [])]
        return entries

    def _add(self, kinds: dict[str, type[Mechanism]], source: Path, entry: dict[str, Any],
             parent: Pose | None) -> Mechanism:
        name, kind = entry.get("name"), entry.get("kind")
        if not name:
            raise HomeFileError(f"{source}: a mechanism has no 'name'")
        if name in self.mechanisms:
            raise HomeFileError(f"{source}: mechanism '{name}': the name is already used")
        if kind not in kinds:
            raise HomeFileError(f"{source}: mechanism '{name}': unknown kind {kind!r}; "
                                f"known kinds: {', '.join(sorted(kinds))}")
        pose = Pose.from_spec(entry.get("pose"))
        if parent is not None:
            pose = parent.compose(pose)
        ctx = MechanismContext(self.client, self, self.rng, source)
        mech = kinds[kind](ctx, name, pose, dict(entry.get("params") or {}))
        mech.build()
        self.mechanisms[name] = mech
        # Attached entries (e.g. the ArUco tag beside a mechanism) are placed relative to it.
        for i, child in enumerate(entry.get("attached", [])):
            child = dict(child, name=child.get("name") or f"{name}_{child.get('kind')}_{i}")
            self._add(kinds, source, child, parent=pose)
        return mech

    def _build_floor_and_walls(self) -> None:
        c = self.client
        floor = self.spec.get("floor", {"size": [20, 20]})
        sx, sy = (float(v) for v in floor["size"])
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[sx / 2, sy / 2, 0.05], physicsClientId=c)
        visual = p.createVisualShape(p.GEOM_BOX, halfExtents=[sx / 2, sy / 2, 0.05],
                                     rgbaColor=floor.get("rgba", [0.75, 0.7, 0.62, 1]), physicsClientId=c)
        center = floor.get("center", [sx / 2, sy / 2])
        self.floor = p.createMultiBody(0, shape, visual, [center[0], center[1], -0.05], physicsClientId=c)
        for wall in self.spec.get("walls", []):
            self.walls.append(self._wall(wall))

    def _wall(self, wall: dict[str, Any]) -> int:
        (x0, y0), (x1, y1) = wall["from"], wall["to"]
        height = float(wall.get("height", WALL_HEIGHT_M))
        thickness = float(wall.get("thickness", WALL_THICKNESS_M))
        length = math.hypot(x1 - x0, y1 - y0)
        half = [length / 2 + thickness / 2, thickness / 2, height / 2]
        c = self.client
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
        visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half,
                                     rgbaColor=wall.get("rgba", [0.93, 0.92, 0.88, 1]), physicsClientId=c)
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
        truth["lights"] = {room.name: room.light_on for room in self.rooms}
        return truth


def _site_of(name_or_path: str | Path, file: Path, name: str) -> Site:
    if Path(name_or_path).suffix not in (".yaml", ".yml"):
        return site(str(name_or_path))
    beside = file.parent / SITE_FILE
    return load_site(beside) if beside.is_file() else Site(name=name)


def _home_file(name_or_path: str | Path) -> Path:
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml"):
        if not path.is_file():
            raise HomeFileError(f"home file {path} does not exist")
        return path
    folder = WORLDS_DIR / str(name_or_path)
    if not (folder / "home.yaml").is_file():
        known = sorted(d.name for d in WORLDS_DIR.iterdir() if (d / "home.yaml").is_file())
        raise HomeFileError(f"no home named '{name_or_path}'; known homes: {', '.join(known)}")
    return folder / "home.yaml"


def _load_yaml(path: Path) -> dict[str, Any]:
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f":{mark.line + 1}" if mark else ""
        raise HomeFileError(f"{path}{where}: not valid YAML: {getattr(err, 'problem', err)}") from None
    except OSError as err:
        raise HomeFileError(f"cannot read home file {path}: {err.strerror}") from None
    if not isinstance(data, dict):
        raise HomeFileError(f"{path}: expected a mapping at the top level")
    return data
