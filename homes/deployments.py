"""Deployments (thesis §2.3): which behavior runs in which task frame, given as an offset from a
fiducial tag near the mechanism, stored per home.

The store is SQLite at `$ROSCO_HOME/homes/<home>/deployments.sqlite`. Every change is one
transaction (write-ahead log, synchronous commits): a process killed in the middle of a write
leaves the old row or the new one, never a mix, and every change is kept in a history whose
length is the row's revision. On first use the store imports the home's shipped deployments
(`homes/<home>/deployments.yaml`), once: a shipped entry the user removed stays
removed. Offsets are kept in the units people type: metres and degrees (roll, pitch, yaw about
the tag's fixed x, y, z axes, as ROS's RPY). A deployment also keeps its tag's pose on the map
as perception saw it (`rosco deploy add` with the set running, or the first `adjust` that
needed it): it tells which way is up at the tag, so a person's "1 cm up" can be stored in the
tag's axes.

At run time the task frame is the tag's pose composed with the offset (`task_frame`); the
perception process publishes it as `task_<name>`, a child of `tag_<id>`, once the tag was seen.
"""
from __future__ import annotations

import datetime as dt
import difflib
import math
import re
import sqlite3
import warnings
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Iterator, Literal

import numpy as np
from pydantic import Field, ValidationInfo, field_validator, model_validator
from scipy.spatial.transform import Rotation

from homes import DEPLOYMENTS_FILE, HOMES_DIR, site
from rosco import schema
from rosco.errors import UserError
from rosco.frames import Transform
from rosco.paths import rosco_home
from rosco.schema import FiniteFloat, StrictModel
from rosco.yamlfile import load

REPO = Path(__file__).resolve().parents[1]
FILE_FORMAT = 1
SCHEMA_VERSION = 2              # 2: the tag's pose on the map (tag_x .. tag_yaw, NULL until seen)
NAME_PATTERN = re.compile(r"^[A-Za-z][A-Za-z0-9_-]{0,47}$")
TAG_IDS = range(50)             # DICT_4X4_50, the dictionary perception detects
MAX_OFFSET_M = 3.0              # "near the mechanism": farther is a typo (centimetres for metres?)
BUSY_TIMEOUT_S = 10.0

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS deployments (
    name TEXT PRIMARY KEY,
    behavior TEXT NOT NULL,
    tag_id INTEGER NOT NULL,
    x REAL NOT NULL, y REAL NOT NULL, z REAL NOT NULL,
    roll REAL NOT NULL, pitch REAL NOT NULL, yaw REAL NOT NULL,
    note TEXT NOT NULL,
    revision INTEGER NOT NULL,
    updated TEXT NOT NULL,
    tag_x REAL, tag_y REAL, tag_z REAL, tag_roll REAL, tag_pitch REAL, tag_yaw REAL
);
CREATE TABLE IF NOT EXISTS history (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    name TEXT NOT NULL,
    revision INTEGER NOT NULL,
    at TEXT NOT NULL,
    change TEXT NOT NULL,
    x REAL NOT NULL, y REAL NOT NULL, z REAL NOT NULL,
    roll REAL NOT NULL, pitch REAL NOT NULL, yaw REAL NOT NULL
);
CREATE INDEX IF NOT EXISTS history_by_name ON history (name, revision);
"""
TAG_COLUMNS = ("tag_x", "tag_y", "tag_z", "tag_roll", "tag_pitch", "tag_yaw")
AdjustAxes = Literal["task", "view"]
FLAT_TAG_DEG = 45.0             # a tag whose face is this close to up or down lies flat: read like a page


class DeploymentError(UserError):
    """A deployment that cannot be stored or found; the message says what to fix."""


@dataclass(frozen=True)
class Offset:
    """The task frame in the tag's frame (or a tag on the map): xyz in metres, roll/pitch/yaw in degrees."""

    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def transform(self) -> Transform:
        return Transform(np.array(self.xyz, dtype=float), Rotation.from_euler("xyz", self.rpy_deg, degrees=True))

    @classmethod
    def of(cls, transform: Transform) -> "Offset":
        """The offset of a transform, in the stored units (rounded off float noise)."""
        with warnings.catch_warnings():   # pitch ±90° (a wall tag's task frame) is gimbal lock: still exact
            warnings.simplefilter("ignore", UserWarning)
            rpy = transform.rotation.as_euler("xyz", degrees=True)
        return cls(tuple(_tidy(v) for v in transform.translation), tuple(_tidy(v) for v in rpy))

    def moved(self, axes: Rotation, dxyz: tuple[float, float, float],
              drpy_deg: tuple[float, float, float]) -> "Offset":
        """Moved by dxyz along `axes` (given in the tag's frame) and turned about its own origin
        by roll, pitch, yaw about those axes: "2 cm along x", "5° about z".

        (Adding to roll/pitch/yaw instead would, at a wall tag's pitch of -90°, turn roll and yaw
        about one and the same axis.)
        """
        task = self.transform()
        turn = axes * Rotation.from_euler("xyz", drpy_deg, degrees=True) * axes.inv()
        return Offset.of(Transform(task.translation + axes.apply(dxyz), turn * task.rotation))


@dataclass(frozen=True)
class Deployment:
    name: str
    behavior: str                 # a behavior file, as given (relative paths stay portable)
    tag_id: int
    offset: Offset
    note: str = ""
    revision: int = 0
    updated: str = ""
    tag_pose: Offset | None = None   # the tag on the map, as perception saw it; None until seen

    @property
    def frame(self) -> str:
        return task_frame_name(self.name)

    @property
    def tag_frame(self) -> str:
        return tag_frame(self.tag_id)

    def as_dict(self) -> dict[str, Any]:
        return {"name": self.name, "behavior": self.behavior, "tag": self.tag_id,
                "offset": {"xyz": list(self.offset.xyz), "rpy_deg": list(self.offset.rpy_deg)},
                "note": self.note, "revision": self.revision, "updated": self.updated,
                "frame": self.frame, "tag_frame": self.tag_frame,
                "tag_pose": None if self.tag_pose is None else {"xyz": list(self.tag_pose.xyz),
                                                                "rpy_deg": list(self.tag_pose.rpy_deg)}}


@dataclass(frozen=True)
class Change:
    revision: int
    at: str
    change: str
    offset: Offset


def _tidy(value: float) -> float:
    return round(float(value), 9) + 0.0     # + 0.0: no "-0.0" in listings


def task_frame(tag: Transform, deployment: Deployment) -> Transform:
    """The deployment's task frame in the frame `tag` is given in: tag pose ∘ offset."""
    return tag * deployment.offset.transform()


def view_axes(tag_in_map: Rotation) -> Rotation:
    """Forward, left and up as a person means them, standing where the robot faces the tag: x
    away from the robot into the tag, y to its left, z up against gravity; in the tag's axes.

    Only the tag's tilt against gravity counts, not which way on the map it faces. A tag lying
    flat (its face within FLAT_TAG_DEG of up or down) is read like a page: forward along its top (y).
    """
    up = tag_in_map.inv().apply([0.0, 0.0, 1.0])

    def level(axis: list[float]) -> np.ndarray:
        return np.asarray(axis, float) - up * (np.asarray(axis, float) @ up)

    out = level([0.0, 0.0, 1.0])
    forward = -out if np.linalg.norm(out) >= math.sin(math.radians(FLAT_TAG_DEG)) else level([0.0, 1.0, 0.0])
    forward /= np.linalg.norm(forward)
    return Rotation.from_matrix(np.column_stack([forward, np.cross(up, forward), up]))


def start_pose_name(deployment: Deployment, home: str) -> str | None:
    """The home's parking pose in front of the deployment (site.yaml names them after the deployments)."""
    try:
        poses = site(home).robot_start.poses
    except UserError:       # a store without a site folder: no named poses
        return None
    return deployment.name if deployment.name in poses else None


def where_to_look(deployment: Deployment, home: str) -> str:
    """What a person does when the deployment's tag is not in the head camera's view."""
    pose = start_pose_name(deployment, home)
    place = (f"`rosco sim place {pose}` puts it in front of it" if pose else
             "`rosco sim place X,Y,YAW_DEG` puts it where you say (about 1.5 m in front of the tag, facing it)")
    return (f"put the robot where its head camera sees tag {deployment.tag_id}: on the simulator {place}; "
            f"`rosco where` shows what the robot sees now")


def tag_not_in_view(deployment: Deployment, home: str) -> str:
    """The executive's reason when a deployment's tag is not in view: what is wrong and what to do."""
    return f"deployment '{deployment.name}': tag {deployment.tag_id} is not in view: {where_to_look(deployment, home)}"


def task_frame_edges(deployments: list[Deployment], known_tags: set[int]) -> list[tuple[str, str, Transform]]:
    """(parent tag frame, task frame, offset) of every deployment whose tag has been seen."""
    return [(d.tag_frame, d.frame, d.offset.transform()) for d in deployments if d.tag_id in known_tags]


def behavior_path(behavior: str) -> Path | None:
    """Where a behavior file is: as given, else relative to the ROSCo checkout; None if missing."""
    path = Path(behavior).expanduser()
    for candidate in ([path] if path.is_absolute() else [Path.cwd() / path, REPO / path]):
        if candidate.is_file():
            return candidate
    return None


def tag_frame(tag_id: int) -> str:
    """The frame perception keeps a tag's last seen pose in."""
    return f"tag_{tag_id}"


def task_frame_name(deployment: str) -> str:
    """The frame a deployed behavior's task frame is published as, hanging from its tag."""
    return f"task_{deployment}"


# -- validation ------------------------------------------------------------------------------

def check_name(name: str, what: str = "deployment name") -> str:
    if not isinstance(name, str) or not NAME_PATTERN.match(name):
        raise DeploymentError(f"{what} {name!r} is not usable: start with a letter, then letters, digits, "
                              f"'_' or '-', at most 48 characters (it names the frame task_<name>)")
    return name


def check_behavior(behavior: Any) -> str:
    if not isinstance(behavior, str) or not behavior.strip():
        raise DeploymentError("the behavior must be a file name, e.g. behaviors/open_drawer.yaml")
    if Path(behavior).suffix not in (".yaml", ".yml"):
        raise DeploymentError(f"behavior file {behavior!r} is not a .yaml file (behaviors are saved as YAML)")
    return behavior


def check_tag(tag_id: Any) -> int:
    if isinstance(tag_id, bool) or not isinstance(tag_id, (int, np.integer)) or int(tag_id) not in TAG_IDS:
        raise DeploymentError(f"tag id {tag_id!r} is not a DICT_4X4_50 ArUco id: use a whole number "
                              f"from {TAG_IDS.start} to {TAG_IDS.stop - 1}")
    return int(tag_id)


def check_offset(offset: Offset) -> Offset:
    values = (*offset.xyz, *offset.rpy_deg)
    if len(offset.xyz) != 3 or len(offset.rpy_deg) != 3 or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in values):
        raise DeploymentError(f"the offset must be six finite numbers: X Y Z (m) ROLL PITCH YAW (deg), "
                              f"got {list(values)}")
    far = [f"{axis}={v:g}" for axis, v in zip("xyz", offset.xyz) if abs(v) > MAX_OFFSET_M]
    if far:
        raise DeploymentError(f"offset {', '.join(far)} m is more than {MAX_OFFSET_M:g} m from the tag: "
                              f"offsets are in metres (2 cm is 0.02), and the tag should be near the mechanism")
    return Offset(tuple(float(v) for v in offset.xyz), tuple(float(v) for v in offset.rpy_deg))


def check_tag_pose(pose: Offset | None) -> Offset | None:
    if pose is None:
        return None
    values = (*pose.xyz, *pose.rpy_deg)
    if len(pose.xyz) != 3 or len(pose.rpy_deg) != 3 or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in values):
        raise DeploymentError(f"the tag pose must be six finite numbers: X Y Z (m) ROLL PITCH YAW (deg) on the "
                              f"map, got {list(values)}")
    return Offset(tuple(float(v) for v in pose.xyz), tuple(float(v) for v in pose.rpy_deg))


def check_home(home: str) -> str:
    return check_name(home, "home name")


# -- the store -------------------------------------------------------------------------------

class DeploymentStore:
    """The deployments of one home, in SQLite; each method is one transaction."""

    def __init__(self, home: str = "default", root: Path | None = None) -> None:
        self.home = check_home(home)
        self.path = (root or rosco_home() / "homes") / home / "deployments.sqlite"
        self.shipped = HOMES_DIR / home / DEPLOYMENTS_FILE

    # -- reading -------------------------------------------------------------------------
    def signature(self) -> tuple[tuple[int, int] | None, ...]:
        """Changes whenever a transaction wrote (SQLite writes the database or its WAL file), so a
        reader can skip reading a store that did not change: (mtime ns, size) of both files."""
        out = []
        for path in (self.path, self.path.with_name(self.path.name + "-wal")):
            try:
                stat = path.stat()
            except FileNotFoundError:
                out.append(None)
            else:
                out.append((stat.st_mtime_ns, stat.st_size))
        return tuple(out)

    def list(self) -> list[Deployment]:
        with self._transaction(write=False) as db:
            return [_row_to_deployment(r) for r in db.execute("SELECT * FROM deployments ORDER BY name")]

    def get(self, name: str) -> Deployment:
        with self._transaction(write=False) as db:
            return self._get(db, name)

    def exists(self, name: str) -> bool:
        with self._transaction(write=False) as db:
            return _exists(db, name)

    def history(self, name: str, limit: int = 10) -> list[Change]:
        with self._transaction(write=False) as db:
            self._get(db, name)
            rows = db.execute("SELECT * FROM history WHERE name = ? ORDER BY revision DESC LIMIT ?",
                              (name, limit)).fetchall()
        return [Change(r["revision"], r["at"], r["change"],
                       Offset((r["x"], r["y"], r["z"]), (r["roll"], r["pitch"], r["yaw"]))) for r in rows]

    # -- writing -------------------------------------------------------------------------
    def add(self, deployment: Deployment) -> Deployment:
        deployment = check_deployment(deployment)
        with self._transaction() as db:
            if _exists(db, deployment.name):
                raise self.already_exists(deployment.name)
            return _write(db, deployment, 1, "add")

    def already_exists(self, name: str) -> DeploymentError:
        return DeploymentError(f"deployment '{name}' already exists in home '{self.home}': nudge it with "
                               f"`rosco deploy adjust {name} --dx ...`, or `rosco deploy remove {name}` first")

    def adjust(self, name: str, dxyz: tuple[float, float, float], drpy_deg: tuple[float, float, float],
               axes: AdjustAxes = "task", tag_pose: Offset | None = None) -> tuple[Deployment, Deployment]:
        """Moves and turns the task frame about its origin (after a miss); (before, after).

        axes "task": along the task frame's own axes (programs, e.g. a learner); "view": forward,
        left and up as the robot facing the tag sees them (people: `rosco deploy adjust`), which
        needs the tag's pose on the map: the stored one, or `tag_pose` (a fresh look, stored too).
        """
        with self._transaction() as db:
            before = self._get(db, name)
            seen = replace(before, tag_pose=check_tag_pose(tag_pose)) if tag_pose is not None else before
            if axes == "task":
                frame = before.offset.transform().rotation
            elif seen.tag_pose is not None:
                frame = view_axes(seen.tag_pose.transform().rotation)
            else:
                raise DeploymentError(f"deployment '{name}' does not know its tag's pose on the map yet, so "
                                      f"up and forward at the tag are unknown: look at tag {before.tag_id} first")
            after = replace(seen, offset=check_offset(before.offset.moved(frame, dxyz, drpy_deg)))
            return before, _write(db, after, before.revision + 1, "adjust")

    def remove(self, name: str) -> Deployment:
        with self._transaction() as db:
            gone = self._get(db, name)
            db.execute("DELETE FROM deployments WHERE name = ?", (name,))
            db.execute("DELETE FROM history WHERE name = ?", (name,))
            return gone

    def import_file(self, path: Path, replace_existing: bool = False) -> dict[str, list[str]]:
        """Adds the file's deployments (all or none); existing names are skipped unless replaced."""
        entries = load_deployments_file(path)
        with self._transaction() as db:
            return _import(db, entries, replace_existing)

    # -- internals -----------------------------------------------------------------------
    def _get(self, db: sqlite3.Connection, name: str) -> Deployment:
        row = db.execute("SELECT * FROM deployments WHERE name = ?", (name,)).fetchone()
        if row is None:
            known = [r[0] for r in db.execute("SELECT name FROM deployments ORDER BY name")]
            close = difflib.get_close_matches(name, known, n=3, cutoff=0.5)
            hint = (f"; did you mean {', '.join(repr(c) for c in close)}?" if close else
                    f"; known: {', '.join(known)}" if known else "; it has none yet (`rosco deploy add`)")
            raise DeploymentError(f"no deployment named '{name}' in home '{self.home}'{hint}")
        return _row_to_deployment(row)

    @contextmanager
    def _transaction(self, write: bool = True) -> Iterator[sqlite3.Connection]:
        """One transaction on a fresh connection: committed on success, rolled back on any error."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        db = sqlite3.connect(self.path, timeout=BUSY_TIMEOUT_S, isolation_level=None)
        try:
            db.row_factory = sqlite3.Row
            db.execute("PRAGMA journal_mode=WAL")
            db.execute("PRAGMA synchronous=FULL")
            db.execute("BEGIN IMMEDIATE" if write or not self._current(db) else "BEGIN")
            try:
                self._create(db)
                yield db
            except BaseException:
                db.execute("ROLLBACK")
                raise
            db.execute("COMMIT")
        except sqlite3.OperationalError as err:
            if "locked" not in str(err):
                raise DeploymentError(f"the deployments database {self.path} cannot be used ({err})") from err
            raise DeploymentError(f"the deployments database {self.path} stayed busy for {BUSY_TIMEOUT_S:g} s "
                                  f"(another rosco command or process is writing): try again") from err
        except sqlite3.DatabaseError as err:
            raise DeploymentError(f"the deployments database {self.path} cannot be used ({err}); "
                                  f"move it away to start afresh") from err
        finally:
            db.close()

    @staticmethod
    def _ready(db: sqlite3.Connection) -> bool:
        return db.execute("SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'meta'").fetchone() is not None

    @classmethod
    def _current(cls, db: sqlite3.Connection) -> bool:
        """Created and of this schema version: a reader needs to write nothing first."""
        return cls._ready(db) and _schema_version(db) == SCHEMA_VERSION

    def _create(self, db: sqlite3.Connection) -> None:
        """The schema, and the shipped deployments on first use (in the caller's transaction)."""
        if self._ready(db):
            self._migrate(db)
            return
        for statement in filter(str.strip, _SCHEMA.split(";")):
            db.execute(statement)
        db.execute("INSERT INTO meta VALUES ('schema', ?)", (str(SCHEMA_VERSION),))
        db.execute("INSERT INTO meta VALUES ('home', ?)", (self.home,))
        if self.shipped.is_file():
            _import(db, load_deployments_file(self.shipped), replace_existing=False)
            db.execute("INSERT INTO meta VALUES ('imported', ?)", (str(self.shipped),))

    def _migrate(self, db: sqlite3.Connection) -> None:
        """A store of an older schema, brought up to this one (in the caller's transaction)."""
        version = _schema_version(db)
        if version > SCHEMA_VERSION:
            raise DeploymentError(f"the deployments database {self.path} has schema {version}, newer than this "
                                  f"ROSCo's {SCHEMA_VERSION}: update ROSCo, or move the database away")
        if version == 1:
            for column in TAG_COLUMNS:
                db.execute(f"ALTER TABLE deployments ADD COLUMN {column} REAL")
            # The shipped tag poses fill in the shipped deployments that still hang from their tag.
            for entry in load_deployments_file(self.shipped) if self.shipped.is_file() else []:
                if entry.tag_pose is not None:
                    db.execute(f"UPDATE deployments SET {', '.join(c + ' = ?' for c in TAG_COLUMNS)} "
                               "WHERE name = ? AND tag_id = ? AND tag_x IS NULL",
                               (*entry.tag_pose.xyz, *entry.tag_pose.rpy_deg, entry.name, entry.tag_id))
        if version < SCHEMA_VERSION:
            db.execute("UPDATE meta SET value = ? WHERE key = 'schema'", (str(SCHEMA_VERSION),))


def _schema_version(db: sqlite3.Connection) -> int:
    row = db.execute("SELECT value FROM meta WHERE key = 'schema'").fetchone()
    return int(row[0]) if row else 1


def check_deployment(deployment: Deployment) -> Deployment:
    return replace(deployment, name=check_name(deployment.name), behavior=check_behavior(deployment.behavior),
                   tag_id=check_tag(deployment.tag_id), offset=check_offset(deployment.offset),
                   note=str(deployment.note or ""), tag_pose=check_tag_pose(deployment.tag_pose))


def _exists(db: sqlite3.Connection, name: str) -> bool:
    return db.execute("SELECT 1 FROM deployments WHERE name = ?", (name,)).fetchone() is not None


def _write(db: sqlite3.Connection, deployment: Deployment, revision: int, change: str) -> Deployment:
    now = dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds")
    stored = replace(deployment, revision=revision, updated=now)
    (x, y, z), (roll, pitch, yaw) = stored.offset.xyz, stored.offset.rpy_deg
    tag = (None,) * 6 if stored.tag_pose is None else (*stored.tag_pose.xyz, *stored.tag_pose.rpy_deg)
    columns = ("name", "behavior", "tag_id", "x", "y", "z", "roll", "pitch", "yaw", "note", "revision", "updated",
               *TAG_COLUMNS)
    db.execute(f"INSERT OR REPLACE INTO deployments ({', '.join(columns)}) VALUES ({', '.join('?' * len(columns))})",
               (stored.name, stored.behavior, stored.tag_id, x, y, z, roll, pitch, yaw, stored.note,
                revision, now, *tag))
    db.execute("INSERT INTO history (name, revision, at, change, x, y, z, roll, pitch, yaw) "
               "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)", (stored.name, revision, now, change, x, y, z, roll, pitch, yaw))
    return stored


def _import(db: sqlite3.Connection, entries: list[Deployment], replace_existing: bool) -> dict[str, list[str]]:
    done: dict[str, list[str]] = {"added": [], "replaced": [], "skipped": []}
    for entry in entries:
        row = db.execute("SELECT revision FROM deployments WHERE name = ?", (entry.name,)).fetchone()
        if row is None:
            _write(db, entry, 1, "import")
            done["added"].append(entry.name)
        elif replace_existing:
            _write(db, entry, row[0] + 1, "import")
            done["replaced"].append(entry.name)
        else:
            done["skipped"].append(entry.name)
    return done


def _row_to_deployment(row: sqlite3.Row) -> Deployment:
    tag = [row[c] for c in TAG_COLUMNS]
    return Deployment(row["name"], row["behavior"], row["tag_id"],
                      Offset((row["x"], row["y"], row["z"]), (row["roll"], row["pitch"], row["yaw"])),
                      row["note"], row["revision"], row["updated"],
                      None if tag[0] is None else Offset(tuple(tag[:3]), tuple(tag[3:])))


# -- files -----------------------------------------------------------------------------------

class _OffsetEntry(StrictModel):
    xyz: list[FiniteFloat] = Field([0.0, 0.0, 0.0], min_length=3, max_length=3,
                                   description="the task frame's origin [x, y, z] in metres, in the tag's frame")
    rpy_deg: list[FiniteFloat] = Field([0.0, 0.0, 0.0], min_length=3, max_length=3,
                                       description="its roll, pitch, yaw [r, p, y] in degrees about the tag's axes")


class _TagPoseEntry(StrictModel):
    xyz: list[FiniteFloat] = Field(min_length=3, max_length=3, description="the tag's centre [x, y, z] in metres "
                                                                            "on the map")
    rpy_deg: list[FiniteFloat] = Field(min_length=3, max_length=3,
                                       description="its roll, pitch, yaw [r, p, y] in degrees about the map's axes")


class _DeploymentEntry(StrictModel):
    name: str = Field(description="the deployment's name (it names the frame task_<name>)")
    behavior: str = Field(description="the behavior file, e.g. behaviors/open_drawer.yaml")
    tag: int = Field(description=f"the ArUco tag id ({TAG_IDS.start}..{TAG_IDS.stop - 1}) beside the mechanism")
    offset: _OffsetEntry = _OffsetEntry()
    tag_pose: _TagPoseEntry | None = Field(None, description="where perception saw the tag on the map (`rosco "
                                                             "where --json`): it tells adjust which way is up there")
    note: str = ""

    @field_validator("name", "behavior", "tag")
    @classmethod
    def _usable(cls, value: Any, info: ValidationInfo) -> Any:
        return _checked_field({"name": check_name, "behavior": check_behavior, "tag": check_tag}[info.field_name],
                              value)

    @field_validator("offset")
    @classmethod
    def _offset(cls, offset: _OffsetEntry) -> _OffsetEntry:
        _checked_field(check_offset, Offset(tuple(offset.xyz), tuple(offset.rpy_deg)))
        return offset


def _checked_field(check: Any, value: Any) -> Any:
    """A store check as a field validator: its DeploymentError becomes the field's message."""
    try:
        check(value)
    except DeploymentError as err:
        raise ValueError(str(err)) from None
    return value


class _DeploymentsFile(StrictModel):
    format: Literal[1] = Field(description=f"the file format: {FILE_FORMAT}")
    home: str | None = Field(None, description="the home these deployments are for")
    deployments: list[_DeploymentEntry] = Field(description="the list of deployments")

    @model_validator(mode="after")
    def _unique(self) -> "_DeploymentsFile":
        schema.require_unique_names(self.deployments, "deployments", lambda name: (
            f"the name '{name}' is used twice in the file; give each deployment its own"))
        return self


def _place(loc: tuple[str | int, ...]) -> str | None:
    if len(loc) == 2 and loc[0] == "deployments" and isinstance(loc[1], int):
        return f"deployments[{loc[1] + 1}]"   # counted from 1, as in a field's path
    return None


def load_deployments_file(path: Path) -> list[Deployment]:
    """The deployments of a YAML file (format 1): every problem of the file, each naming its line and field."""
    try:
        spec = schema.validate(_DeploymentsFile, load(Path(path), expect="format: 1 and a list 'deployments:'"),
                               path, place=_place)
    except UserError as err:   # the file's problems, as the store's callers expect them
        raise DeploymentError(str(err)) from None
    return [Deployment(e.name, e.behavior, e.tag, Offset(tuple(e.offset.xyz), tuple(e.offset.rpy_deg)), e.note,
                       tag_pose=None if e.tag_pose is None else Offset(tuple(e.tag_pose.xyz),
                                                                       tuple(e.tag_pose.rpy_deg)))
            for e in spec.deployments]
