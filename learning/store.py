"""The learner's store (SPEC §7): everything the learner knows of a home, in one SQLite database.

The database is `$ROSCO_HOME/learning/<home>/learner.sqlite`; camera images are files in the
`images/` folder beside it, named in the database relative to that folder. It holds the actions
(a behavior at a deployment, its complementary action, its verification function, the user's seed
point), the scans (the candidates' 3D points and feature vectors of one RGB-D capture), the
labels, the PCA bases, the classifiers' hyperparameters, the practice poses and the history
(label counts, margin counts, why learning stopped).

Every write is one transaction (write-ahead log, synchronous commits, foreign keys enforced):
a learner killed at any moment restarts from its last committed label, and a reader sees only
committed rows. Arrays are stored as little-endian BLOBs with their shape and length checked by
the schema, never pickled; a classifier is rebuilt from its labels (`dataset(up_to=...)`) and
the stored hyperparameters. An image is written first (atomically: a temporary file, fsync,
rename, fsync of the folder), then its scan row: a learner killed between the two leaves an
unreferenced file, which `vacuum_orphans` removes.

A `LearnerStore` keeps one connection open: use it from one thread (open one store per thread
or process; they may share the database).
"""
from __future__ import annotations

import datetime as dt
import difflib
import hashlib
import json
import math
import re
import sqlite3
import threading
import time
import uuid
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator, Literal, Mapping, NamedTuple, Sequence

import numpy as np

from rosco.errors import UserError
from rosco.files import make_folder, write_file_atomically
from rosco.paths import rosco_home

SCHEMA_VERSION = 2         # 2: actions.query (how practice picks its tries)
DATABASE_FILE = "learner.sqlite"
IMAGES_DIR = "images"
BUSY_TIMEOUT_S = 10.0
ORPHAN_AGE_S = 60.0       # an unreferenced image younger than this may be a scan another process is adding
NAME_PATTERN = re.compile(r"^[A-Za-z][A-Za-z0-9_-]{0,47}$")
FUNCTION_PATTERN = re.compile(r"^[A-Za-z_][A-Za-z0-9_.]{0,99}$")
IMAGE_NAME_PATTERN = re.compile(r"^[a-z][a-z0-9_]{0,31}\.[a-z0-9]{1,8}$")     # "rgb.jpg", "depth.png"
QUERIES: tuple[str, ...] = ("active", "random")    # practice's query: the margin rule, or the random baseline
Source = Literal["seed", "practice", "execution", "retry"]
SOURCES: tuple[str, ...] = ("seed", "practice", "execution", "retry")
FEATURES = np.dtype("<f4")           # candidates' positions and features
BASIS_DTYPES = {"<f4": np.dtype("<f4"), "<f8": np.dtype("<f8")}
BASIS_ARRAYS = ("mean", "scale", "components", "low", "high")

_SCHEMA = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL) STRICT;
CREATE TABLE actions (
    id INTEGER PRIMARY KEY,
    name TEXT NOT NULL UNIQUE,
    deployment TEXT NOT NULL,
    behavior TEXT NOT NULL,
    complement TEXT,
    verification TEXT NOT NULL,
    verification_params TEXT NOT NULL CHECK (json_valid(verification_params)),
    seed_frame TEXT NOT NULL,
    seed_x REAL NOT NULL, seed_y REAL NOT NULL, seed_z REAL NOT NULL,
    created TEXT NOT NULL,
    updated TEXT NOT NULL,
    query TEXT NOT NULL DEFAULT 'active' CHECK (query IN ('active', 'random'))
) STRICT;
CREATE TABLE practice_poses (
    id INTEGER PRIMARY KEY,
    action_id INTEGER NOT NULL REFERENCES actions (id) ON DELETE CASCADE,
    ord INTEGER NOT NULL CHECK (ord >= 1),
    x REAL NOT NULL, y REAL NOT NULL, yaw REAL NOT NULL,
    visits INTEGER NOT NULL DEFAULT 0 CHECK (visits >= 0),
    last_scan_id INTEGER REFERENCES scans (id) ON DELETE SET NULL,
    labels_this_view INTEGER NOT NULL DEFAULT 0 CHECK (labels_this_view >= 0),
    finished TEXT,
    UNIQUE (action_id, ord)
) STRICT;
CREATE TABLE pca_bases (
    id INTEGER PRIMARY KEY,
    action_id INTEGER NOT NULL REFERENCES actions (id) ON DELETE CASCADE,
    version INTEGER NOT NULL CHECK (version >= 1),
    input_dim INTEGER NOT NULL CHECK (input_dim >= 1),
    components INTEGER NOT NULL CHECK (components >= 1),
    fitted_on_scan_id INTEGER REFERENCES scans (id) ON DELETE SET NULL,
    created TEXT NOT NULL,
    UNIQUE (action_id, version)
) STRICT;
CREATE TABLE pca_arrays (
    basis_id INTEGER NOT NULL REFERENCES pca_bases (id) ON DELETE CASCADE,
    name TEXT NOT NULL CHECK (name IN ('mean', 'scale', 'components', 'low', 'high')),
    dtype TEXT NOT NULL CHECK (dtype IN ('<f4', '<f8')),
    rows INTEGER NOT NULL CHECK (rows >= 0),
    cols INTEGER CHECK (cols >= 0),
    data BLOB NOT NULL CHECK (length(data) = rows * coalesce(cols, 1) * (CASE dtype WHEN '<f4' THEN 4 ELSE 8 END)),
    PRIMARY KEY (basis_id, name)
) STRICT;
CREATE TABLE scans (
    id INTEGER PRIMARY KEY,
    action_id INTEGER NOT NULL REFERENCES actions (id) ON DELETE CASCADE,
    stamp REAL NOT NULL,
    practice_pose_id INTEGER REFERENCES practice_poses (id) ON DELETE SET NULL,
    base_x REAL, base_y REAL, base_yaw REAL,
    basis_version INTEGER,
    candidates INTEGER NOT NULL CHECK (candidates >= 0),
    feature_dim INTEGER NOT NULL CHECK (feature_dim >= 0),
    positions BLOB NOT NULL CHECK (length(positions) = candidates * 3 * 4),
    features BLOB NOT NULL CHECK (length(features) = candidates * feature_dim * 4),
    pixels BLOB CHECK (pixels IS NULL OR length(pixels) = candidates * 2 * 4),
    CHECK ((base_x IS NULL) = (base_y IS NULL) AND (base_y IS NULL) = (base_yaw IS NULL)),
    FOREIGN KEY (action_id, basis_version) REFERENCES pca_bases (action_id, version)
) STRICT;
CREATE INDEX scans_by_action ON scans (action_id, id);
CREATE TABLE scan_images (
    scan_id INTEGER NOT NULL REFERENCES scans (id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    file TEXT NOT NULL UNIQUE,
    size INTEGER NOT NULL CHECK (size >= 0),
    sha256 TEXT NOT NULL CHECK (length(sha256) = 64),
    PRIMARY KEY (scan_id, name)
) STRICT;
CREATE TABLE labels (
    id INTEGER PRIMARY KEY,
    action_id INTEGER NOT NULL REFERENCES actions (id) ON DELETE CASCADE,
    n INTEGER NOT NULL CHECK (n >= 1),
    scan_id INTEGER NOT NULL REFERENCES scans (id) ON DELETE CASCADE,
    candidate INTEGER NOT NULL CHECK (candidate >= 0),
    x REAL NOT NULL, y REAL NOT NULL, z REAL NOT NULL,
    label INTEGER NOT NULL CHECK (label IN (-1, 1)),
    source TEXT NOT NULL CHECK (source IN ('seed', 'practice', 'execution', 'retry')),
    stamp REAL NOT NULL,
    reading TEXT NOT NULL CHECK (json_valid(reading)),
    UNIQUE (action_id, n)
) STRICT;
CREATE INDEX labels_by_scan ON labels (scan_id, candidate);
CREATE TABLE classifiers (
    id INTEGER PRIMARY KEY,
    action_id INTEGER NOT NULL REFERENCES actions (id) ON DELETE CASCADE,
    version INTEGER NOT NULL CHECK (version >= 1),
    kind TEXT NOT NULL,
    hyperparameters TEXT NOT NULL CHECK (json_valid(hyperparameters)),
    trained_on_labels INTEGER NOT NULL CHECK (trained_on_labels >= 0),
    basis_version INTEGER,
    created TEXT NOT NULL,
    UNIQUE (action_id, version),
    FOREIGN KEY (action_id, basis_version) REFERENCES pca_bases (action_id, version)
) STRICT;
CREATE TABLE history (
    id INTEGER PRIMARY KEY,
    action_id INTEGER NOT NULL REFERENCES actions (id) ON DELETE CASCADE,
    stamp REAL NOT NULL,
    labels INTEGER NOT NULL CHECK (labels >= 0),
    margin INTEGER CHECK (margin >= 0),
    stop_reason TEXT,
    detail TEXT NOT NULL CHECK (json_valid(detail))
) STRICT;
CREATE INDEX history_by_action ON history (action_id, id);
"""
_TABLES = ("meta", "actions", "practice_poses", "pca_bases", "pca_arrays", "scans", "scan_images", "labels",
           "classifiers", "history")


class LearnerStoreError(UserError):
    """A learner database that cannot be used, or a request it cannot answer; the message says what to do."""


# -- records ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class Action:
    """A behavior B the learner learns where to apply, at one deployment (its task frame)."""

    name: str
    deployment: str
    behavior: str                       # the behavior file, as given
    verification: str                   # the verification function V(before, after)'s name
    verification_params: dict[str, Any] = field(default_factory=dict)
    seed: tuple[float, float, float] = (0.0, 0.0, 0.0)    # the user's point, in `seed_frame`
    seed_frame: str = ""                # default: the deployment's task frame, task_<deployment>
    complement: str | None = None       # the complementary action B*'s name (it may be created later)
    created: str = ""
    updated: str = ""
    query: str = "active"               # how practice picks its tries: QUERIES


@dataclass(frozen=True)
class Scan:
    """One RGB-D capture: its candidates (3D points and feature vectors) and its image files."""

    id: int
    action: str
    stamp: float
    candidates: int
    feature_dim: int
    basis_version: int | None           # the features are in this PCA basis; None: not reduced
    practice_pose: int | None           # the order of the practice pose this view followed
    base_pose: tuple[float, float, float] | None     # where the robot stood: x, y (m), yaw (rad) on the map
    images: dict[str, str]              # image name ("rgb.jpg") -> file relative to the images folder
    has_pixels: bool = False            # each candidate's (u, v) in the scan's high-resolution image is stored


@dataclass(frozen=True)
class Label:
    n: int                              # the action's label number: 1, 2, ... in the order taken
    action: str
    scan: int
    candidate: int                      # the candidate's index in its scan
    point: tuple[float, float, float]
    label: int                          # +1 success, -1 failure
    source: str
    stamp: float
    reading: dict[str, Any]             # what the verification function read


@dataclass(frozen=True, eq=False)
class PcaBasis:
    """features -> ((features - mean) / scale) @ components.T, then (optionally) min-max scaled
    from [low, high] to [-1, 1]. Arrays keep their dtype (float32 or float64) bit for bit."""

    mean: np.ndarray                    # (d,)
    scale: np.ndarray                   # (d,)
    components: np.ndarray              # (k, d)
    low: np.ndarray | None = None       # (k,)
    high: np.ndarray | None = None      # (k,)
    version: int = 0                    # given by the store
    fitted_on_scan: int | None = None


@dataclass(frozen=True)
class ClassifierRecord:
    """What rebuilds a classifier: its kind and hyperparameters, trained on labels 1..trained_on_labels."""

    action: str
    version: int
    kind: str
    hyperparameters: dict[str, Any]
    trained_on_labels: int
    basis_version: int | None
    created: str


@dataclass(frozen=True)
class PracticePose:
    action: str
    order: int                          # 1, 2, ... in the order practised
    pose: tuple[float, float, float]    # x, y (m), yaw (rad) on the map
    visits: int                         # scans taken after visiting it
    labels_this_view: int               # labels on the scan of its latest visit
    finished: str | None                # why practice from here stopped (e.g. "converged"); None: not yet


@dataclass(frozen=True)
class HistoryEntry:
    action: str
    stamp: float
    labels: int
    margin: int | None                  # unlabeled candidates inside the margin, if counted
    stop_reason: str | None             # why learning stopped ("converged", "label budget", ...); None: going on
    detail: dict[str, Any]


class Dataset(NamedTuple):
    """An action's labeled candidates, in label order: features (n, d) float32, positions (n, 3)
    float64 (the points acted at), labels (n,) of ±1. Without labels the features are (0, 0)."""

    features: np.ndarray
    positions: np.ndarray
    labels: np.ndarray


class _Unchanged:
    def __repr__(self) -> str:
        return "UNCHANGED"


UNCHANGED: Any = _Unchanged()


# -- atomic files ----------------------------------------------------------------------------

# -- validation ------------------------------------------------------------------------------

def check_name(name: Any, what: str = "action name") -> str:
    if not isinstance(name, str) or not NAME_PATTERN.match(name):
        raise LearnerStoreError(f"{what} {name!r} is not usable: start with a letter, then letters, digits, "
                                f"'_' or '-', at most 48 characters")
    return name


def _finite(values: Sequence[Any], what: str, count: int) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in values)
    except (TypeError, ValueError):
        out = ()
    if len(out) != count or not all(math.isfinite(v) for v in out) or any(isinstance(v, bool) for v in values):
        raise LearnerStoreError(f"{what} must be {count} finite numbers, got {values!r}")
    return out


def _index(value: Any, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise LearnerStoreError(f"{what} must be a whole number, not {value!r}")
    return int(value)


def _stamp(stamp: float | None) -> float:
    if stamp is None:
        return time.time()
    return _finite([stamp], "the stamp (seconds)", 1)[0]


def _json(value: Mapping[str, Any] | None, what: str) -> str:
    if value is None:
        value = {}
    if not isinstance(value, Mapping):
        raise LearnerStoreError(f"{what} must be a mapping of names to values, got {type(value).__name__}")
    try:
        return json.dumps(dict(value), sort_keys=True, allow_nan=False)
    except (TypeError, ValueError) as err:
        raise LearnerStoreError(f"{what} must be plain JSON values (numbers, text, lists, mappings): {err}") from None


def _array(value: Any, dtype: np.dtype, what: str, ndim: int) -> np.ndarray:
    try:
        array = np.asarray(value)
    except (TypeError, ValueError) as err:
        raise LearnerStoreError(f"{what} is not an array of numbers ({err})") from None
    if array.ndim != ndim or not (np.issubdtype(array.dtype, np.number) or array.dtype == bool):
        raise LearnerStoreError(f"{what} must be a {ndim}-D array of numbers, got shape {array.shape} "
                                f"of {array.dtype}")
    array = np.ascontiguousarray(array, dtype=dtype)
    if not np.isfinite(array).all():
        raise LearnerStoreError(f"{what} has NaN or infinite values")
    return array


def _blob(array: np.ndarray) -> bytes:
    return np.ascontiguousarray(array).tobytes()


def _unblob(data: bytes, dtype: np.dtype, shape: tuple[int, ...]) -> np.ndarray:
    return np.frombuffer(data, dtype=dtype).reshape(shape).copy()   # a copy: writable, owns its memory


def _now() -> str:
    return dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds")


# -- the store -------------------------------------------------------------------------------

class LearnerStore:
    """The learner's database of one home; each write method is one transaction."""

    def __init__(self, home: str = "default", root: Path | None = None) -> None:
        self.home = check_name(home, "home name")
        self.folder = (root or rosco_home() / "learning") / home
        self.path = self.folder / DATABASE_FILE
        self.images = self.folder / IMAGES_DIR
        # One connection per thread (sqlite3 connections belong to the thread that made them):
        # the learner process answers its actions on several threads.
        self._local = threading.local()
        self._connections: list[sqlite3.Connection] = []
        self._lock = threading.Lock()
        self._closed = False
        try:
            make_folder(self.folder)
        except OSError as err:
            raise LearnerStoreError(f"cannot create the learner's folder {self.folder}: {err.strerror}") from None
        self._connection()

    def close(self) -> None:
        with self._lock:
            self._closed = True
            for db in self._connections:
                db.close()
            self._connections.clear()

    def __enter__(self) -> "LearnerStore":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    # -- actions -------------------------------------------------------------------------
    def create_action(self, name: str, *, deployment: str, behavior: str, verification: str,
                      seed: Sequence[float], verification_params: Mapping[str, Any] | None = None,
                      complement: str | None = None, seed_frame: str | None = None,
                      query: str = "active") -> Action:
        check_name(name)
        if query not in QUERIES:
            raise LearnerStoreError(f"query {query!r} is not one of {', '.join(QUERIES)}: 'active' asks at the "
                                    f"boundary, 'random' is the baseline that asks anywhere")
        check_name(deployment, "deployment name")
        if complement is not None:
            check_name(complement, "complementary action name")
        if not isinstance(behavior, str) or not behavior.strip():
            raise LearnerStoreError("the behavior must be a file name, e.g. behaviors/open_drawer.yaml")
        if not isinstance(verification, str) or not FUNCTION_PATTERN.match(verification):
            raise LearnerStoreError(f"verification function name {verification!r} is not usable: "
                                    f"a Python name, e.g. light_changed")
        frame = f"task_{deployment}" if seed_frame is None else seed_frame
        if not isinstance(frame, str) or not frame.strip():
            raise LearnerStoreError("the seed point's frame must be a frame name, e.g. task_living_light")
        xyz = _finite(seed, "the seed point (x, y, z in metres)", 3)
        params = _json(verification_params, "the verification parameters")
        now = _now()
        with self._write() as db:
            if db.execute("SELECT 1 FROM actions WHERE name = ?", (name,)).fetchone():
                raise LearnerStoreError(f"action '{name}' already exists in the learner database {self.path}: "
                                        f"pick another name")
            db.execute("INSERT INTO actions (name, deployment, behavior, complement, verification, "
                       "verification_params, seed_frame, seed_x, seed_y, seed_z, created, updated, query) "
                       "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                       (name, deployment, behavior, complement, verification, params, frame, *xyz, now, now, query))
            return self._action(db, name)

    def update_action(self, name: str, *, complement: str | None = UNCHANGED, behavior: str = UNCHANGED,
                      verification: str = UNCHANGED, verification_params: Mapping[str, Any] = UNCHANGED,
                      seed: Sequence[float] = UNCHANGED) -> Action:
        """Changes the given fields (complement=None clears the complementary action)."""
        changes: dict[str, Any] = {}
        if complement is not UNCHANGED:
            changes["complement"] = None if complement is None else check_name(complement, "complementary action name")
        if behavior is not UNCHANGED:
            if not isinstance(behavior, str) or not behavior.strip():
                raise LearnerStoreError("the behavior must be a file name, e.g. behaviors/open_drawer.yaml")
            changes["behavior"] = behavior
        if verification is not UNCHANGED:
            if not isinstance(verification, str) or not FUNCTION_PATTERN.match(verification):
                raise LearnerStoreError(f"verification function name {verification!r} is not usable")
            changes["verification"] = verification
        if verification_params is not UNCHANGED:
            changes["verification_params"] = _json(verification_params, "the verification parameters")
        if seed is not UNCHANGED:
            changes.update(zip(("seed_x", "seed_y", "seed_z"), _finite(seed, "the seed point (x, y, z in metres)", 3)))
        with self._write() as db:
            action_id = self._action_id(db, name)
            if changes:
                changes["updated"] = _now()
                db.execute(f"UPDATE actions SET {', '.join(f'{c} = ?' for c in changes)} WHERE id = ?",
                           (*changes.values(), action_id))
            return self._action(db, name)

    def action(self, name: str) -> Action:
        with self._read() as db:
            return self._action(db, name)

    def actions(self) -> list[Action]:
        with self._read() as db:
            return [_row_to_action(r) for r in db.execute("SELECT * FROM actions ORDER BY name")]

    # -- scans ---------------------------------------------------------------------------
    def add_scan(self, action: str, positions: Any, features: Any = None, *,
                 images: Mapping[str, bytes] | None = None, stamp: float | None = None,
                 practice_pose: int | None = None, base_pose: Sequence[float] | None = None,
                 basis_version: int | None = None, pixels: Any = None) -> Scan:
        """A capture's candidates (positions (n, 3) in the task frame, features (n, d); stored as
        float32) and its images ({"rgb.jpg": bytes, ...}). The image files are written first, each
        atomically, then the scan's rows in one transaction. A scan following a practice pose
        starts that pose's new view (visits + 1, labels_this_view 0). `pixels` (n, 2): where each
        candidate is in the scan's image, for overlays."""
        points = _array(positions, FEATURES, "the candidates' positions", 2)
        if points.shape[1:] != (3,):
            raise LearnerStoreError(f"the candidates' positions must be (n, 3), got {points.shape}")
        values = (np.zeros((len(points), 0), FEATURES) if features is None else
                  _array(features, FEATURES, "the candidates' features", 2))
        if len(values) != len(points):
            raise LearnerStoreError(f"{len(points)} candidate positions but {len(values)} feature vectors")
        uv = None if pixels is None else _array(pixels, FEATURES, "the candidates' pixels", 2)
        if uv is not None and uv.shape != (len(points), 2):
            raise LearnerStoreError(f"the candidates' pixels must be ({len(points)}, 2), got {uv.shape}")
        at = _stamp(stamp)
        practice_pose = None if practice_pose is None else _index(practice_pose, "the practice pose's order")
        basis_version = None if basis_version is None else _index(basis_version, "the PCA basis version")
        base = None if base_pose is None else _finite(base_pose, "the base pose (x, y, yaw)", 3)
        images = dict(images or {})
        for image, data in images.items():
            if not isinstance(image, str) or not IMAGE_NAME_PATTERN.match(image):
                raise LearnerStoreError(f"image name {image!r} is not usable: a kind and an extension, "
                                        f"e.g. rgb.jpg or depth.png")
            if not isinstance(data, (bytes, bytearray, memoryview)):
                raise LearnerStoreError(f"image {image} must be bytes (an encoded file), got {type(data).__name__}")
            images[image] = bytes(data)
        with self._read() as db:            # no files for an action that is not there
            self._action_id(db, action)
        token = f"{dt.datetime.now(dt.timezone.utc):%Y%m%dT%H%M%S}-{uuid.uuid4().hex[:12]}"
        written: list[tuple[str, str, int, str]] = []
        try:
            for image, data in images.items():
                file = f"{action}/{token}.{image}"
                try:
                    write_file_atomically(self.images / file, data)
                except OSError as err:
                    raise LearnerStoreError(f"cannot write the image {self.images / file}: {err.strerror}") from None
                written.append((image, file, len(data), hashlib.sha256(data).hexdigest()))
            with self._write() as db:
                action_id = self._action_id(db, action)
                pose_id = None if practice_pose is None else self._practice_pose_id(db, action, action_id,
                                                                                    practice_pose)
                if basis_version is not None:
                    self._basis_id(db, action, action_id, basis_version)
                scan_id = db.execute(
                    "INSERT INTO scans (action_id, stamp, practice_pose_id, base_x, base_y, base_yaw, basis_version,"
                    " candidates, feature_dim, positions, features, pixels)"
                    " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                    (action_id, at, pose_id, *(base or (None, None, None)), basis_version, len(points),
                     values.shape[1], _blob(points), _blob(values), None if uv is None else _blob(uv))).lastrowid
                db.executemany("INSERT INTO scan_images (scan_id, name, file, size, sha256) VALUES (?, ?, ?, ?, ?)",
                               [(scan_id, *w) for w in written])
                if pose_id is not None:
                    db.execute("UPDATE practice_poses SET visits = visits + 1, last_scan_id = ?, labels_this_view = 0 "
                               "WHERE id = ?", (scan_id, pose_id))
                return self._scan(db, scan_id)
        except BaseException:
            for _, file, _, _ in written:     # not referenced: gone now rather than at the next vacuum
                (self.images / file).unlink(missing_ok=True)
            raise

    def scan(self, scan_id: int) -> Scan:
        with self._read() as db:
            return self._scan(db, scan_id)

    def scans(self, action: str) -> list[Scan]:
        with self._read() as db:
            action_id = self._action_id(db, action)
            ids = [r[0] for r in db.execute("SELECT id FROM scans WHERE action_id = ? ORDER BY id", (action_id,))]
            return [self._scan(db, i) for i in ids]

    def candidates(self, scan_id: int) -> tuple[np.ndarray, np.ndarray]:
        """A scan's candidates: positions (n, 3) and features (n, d), float32."""
        with self._read() as db:
            row = self._scan_row(db, scan_id, "candidates, feature_dim, positions, features")
            n, d = row["candidates"], row["feature_dim"]
            return _unblob(row["positions"], FEATURES, (n, 3)), _unblob(row["features"], FEATURES, (n, d))

    def pixels(self, scan_id: int) -> np.ndarray | None:
        """Each candidate's (u, v) in the scan's image (n, 2), float32; None if not stored."""
        with self._read() as db:
            row = self._scan_row(db, scan_id, "candidates, pixels")
            return None if row["pixels"] is None else _unblob(row["pixels"], FEATURES, (row["candidates"], 2))

    def image_path(self, scan_id: int, image: str) -> Path:
        found = self.scan(scan_id).images
        if image not in found:
            raise LearnerStoreError(f"scan {scan_id} has no image {image!r}"
                                    f"{'; it has ' + ', '.join(sorted(found)) if found else '; it has none'}")
        return self.images / found[image]

    def read_image(self, scan_id: int, image: str) -> bytes:
        path = self.image_path(scan_id, image)
        try:
            return path.read_bytes()
        except OSError as err:
            raise LearnerStoreError(f"cannot read scan {scan_id}'s image {path}: {err.strerror}") from None

    # -- labels --------------------------------------------------------------------------
    def add_label(self, action: str, scan_id: int, candidate: int, label: int, source: Source, *,
                  reading: Mapping[str, Any] | None = None, stamp: float | None = None,
                  point: Sequence[float] | None = None) -> Label:
        """The outcome of acting at a scan's candidate (one transaction): numbered after the
        action's last label; the point defaults to the candidate's position."""
        if isinstance(label, bool) or label not in (-1, 1):
            raise LearnerStoreError(f"a label is +1 (success) or -1 (failure), not {label!r}")
        if source not in SOURCES:
            raise LearnerStoreError(f"label source {source!r} is not one of {', '.join(SOURCES)}")
        scan_id = _index(scan_id, "the scan id")
        candidate = _index(candidate, "the candidate (an index into the scan)")
        if candidate < 0:
            raise LearnerStoreError(f"the candidate must be an index into the scan, not {candidate}")
        at = _stamp(stamp)
        text = _json(reading, "the verification reading")
        xyz = None if point is None else _finite(point, "the point (x, y, z in metres)", 3)
        with self._write() as db:
            action_id = self._action_id(db, action)
            row = self._scan_row(db, scan_id, "action_id, candidates, practice_pose_id")
            if row["action_id"] != action_id:
                raise LearnerStoreError(f"scan {scan_id} is not a scan of action '{action}'")
            if candidate >= row["candidates"]:
                raise LearnerStoreError(f"scan {scan_id} has {row['candidates']} candidates: "
                                        f"{candidate} is not one of them (0..{row['candidates'] - 1})")
            if xyz is None:
                with db.blobopen("scans", "positions", scan_id, readonly=True) as blob:
                    blob.seek(candidate * 3 * FEATURES.itemsize)
                    xyz = tuple(float(v) for v in np.frombuffer(blob.read(3 * FEATURES.itemsize), FEATURES))
            n = db.execute("SELECT coalesce(max(n), 0) + 1 FROM labels WHERE action_id = ?", (action_id,)).fetchone()[0]
            db.execute("INSERT INTO labels (action_id, n, scan_id, candidate, x, y, z, label, source, stamp, reading) "
                       "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                       (action_id, n, scan_id, candidate, *xyz, int(label), source, at, text))
            if row["practice_pose_id"] is not None:
                db.execute("UPDATE practice_poses SET labels_this_view = labels_this_view + 1 "
                           "WHERE id = ? AND last_scan_id = ?", (row["practice_pose_id"], scan_id))
            return Label(n, action, scan_id, candidate, xyz, int(label), source, at, json.loads(text))

    def label_count(self, action: str) -> int:
        """The number of the action's last committed label (labels are numbered 1, 2, ... without gaps)."""
        with self._read() as db:
            action_id = self._action_id(db, action)
            return db.execute("SELECT coalesce(max(n), 0) FROM labels WHERE action_id = ?", (action_id,)).fetchone()[0]

    def labels(self, action: str, since: int = 0) -> list[Label]:
        """The action's labels numbered above `since`, in order."""
        with self._read() as db:
            action_id = self._action_id(db, action)
            return [_row_to_label(r, action) for r in db.execute(
                "SELECT * FROM labels WHERE action_id = ? AND n > ? ORDER BY n", (action_id, since))]

    def labeled_candidates(self, scan_id: int) -> set[int]:
        with self._read() as db:
            self._scan_row(db, scan_id, "id")
            return {r[0] for r in db.execute("SELECT candidate FROM labels WHERE scan_id = ?", (scan_id,))}

    def dataset(self, action: str, up_to: int | None = None, basis_version: int | None | _Unchanged = UNCHANGED,
                sources: Sequence[str] | None = None) -> Dataset:
        """The action's labeled candidates (labels 1..up_to, or all), in label order; only those of
        scans in `basis_version` if given (None: scans whose features are not reduced). A
        classifier is rebuilt from `dataset(action, up_to=record.trained_on_labels)`."""
        with self._read() as db:
            action_id = self._action_id(db, action)
            query = ("SELECT l.scan_id, l.candidate, l.x, l.y, l.z, l.label, s.feature_dim, s.basis_version "
                     "FROM labels l JOIN scans s ON s.id = l.scan_id WHERE l.action_id = ? AND l.n <= ?")
            args: list[Any] = [action_id, up_to if up_to is not None else 2 ** 62]
            if basis_version is not UNCHANGED:
                query += " AND s.basis_version IS ?"
                args.append(basis_version)
            if sources is not None:
                unknown = [s for s in sources if s not in SOURCES]
                if unknown:
                    raise LearnerStoreError(f"label source {unknown[0]!r} is not one of {', '.join(SOURCES)}")
                query += f" AND l.source IN ({', '.join('?' * len(sources))})"
                args.extend(sources)
            rows = db.execute(query + " ORDER BY l.n", args).fetchall()
            dims = {(r["feature_dim"], r["basis_version"]) for r in rows}
            if len(dims) > 1:
                raise LearnerStoreError(
                    f"action '{action}' has labels on scans with different features "
                    f"({', '.join(f'{d} values in basis {v}' for d, v in sorted(dims, key=str))}): "
                    f"ask for one basis_version")
            dim = rows[0]["feature_dim"] if rows else 0
            features = np.empty((len(rows), dim), FEATURES)
            width = dim * FEATURES.itemsize
            by_scan: dict[int, list[tuple[int, int]]] = {}
            for i, r in enumerate(rows):
                by_scan.setdefault(r["scan_id"], []).append((i, r["candidate"]))
            for scan_id, wanted in by_scan.items():     # only the labeled candidates' rows of each BLOB
                with db.blobopen("scans", "features", scan_id, readonly=True) as blob:
                    for i, candidate in wanted:
                        blob.seek(candidate * width)
                        features[i] = np.frombuffer(blob.read(width), FEATURES)
            positions = np.array([(r["x"], r["y"], r["z"]) for r in rows], dtype=float).reshape(len(rows), 3)
            labels = np.array([r["label"] for r in rows], dtype=np.int64)
            return Dataset(features, positions, labels)

    # -- PCA bases -----------------------------------------------------------------------
    def save_pca_basis(self, action: str, basis: PcaBasis) -> PcaBasis:
        """Stores the basis as the action's next version; returns it with its version."""
        arrays: dict[str, np.ndarray] = {}
        for name in BASIS_ARRAYS:
            value = getattr(basis, name)
            if value is None:
                if name in ("mean", "scale", "components"):
                    raise LearnerStoreError(f"a PCA basis needs {name}")
                continue
            array = np.asarray(value)
            dtype = array.dtype.newbyteorder("<") if array.dtype.kind == "f" else None
            if dtype is None or dtype.str not in BASIS_DTYPES:
                raise LearnerStoreError(f"the PCA basis' {name} must be float32 or float64, got {array.dtype}")
            arrays[name] = _array(array, dtype, f"the PCA basis' {name}", 2 if name == "components" else 1)
        k, d = arrays["components"].shape
        for name, shape in (("mean", (d,)), ("scale", (d,)), ("low", (k,)), ("high", (k,))):
            if name in arrays and arrays[name].shape != shape:
                raise LearnerStoreError(f"the PCA basis' {name} must have shape {shape} for components of shape "
                                        f"{(k, d)}, got {arrays[name].shape}")
        if ("low" in arrays) != ("high" in arrays):
            raise LearnerStoreError("the PCA basis' output scaling needs both low and high, or neither")
        if not (arrays["scale"] != 0).all():
            raise LearnerStoreError("the PCA basis' scale has zeros (a feature would be divided by 0)")
        with self._write() as db:
            action_id = self._action_id(db, action)
            if basis.fitted_on_scan is not None:
                row = self._scan_row(db, basis.fitted_on_scan, "action_id")
                if row["action_id"] != action_id:
                    raise LearnerStoreError(f"scan {basis.fitted_on_scan} is not a scan of action '{action}'")
            version = db.execute("SELECT coalesce(max(version), 0) + 1 FROM pca_bases WHERE action_id = ?",
                                 (action_id,)).fetchone()[0]
            basis_id = db.execute("INSERT INTO pca_bases (action_id, version, input_dim, components, "
                                  "fitted_on_scan_id, created) VALUES (?, ?, ?, ?, ?, ?)",
                                  (action_id, version, d, k, basis.fitted_on_scan, _now())).lastrowid
            db.executemany("INSERT INTO pca_arrays (basis_id, name, dtype, rows, cols, data) VALUES (?, ?, ?, ?, ?, ?)",
                           [(basis_id, name, a.dtype.str, a.shape[0], a.shape[1] if a.ndim == 2 else None, _blob(a))
                            for name, a in arrays.items()])
            return self._pca_basis(db, action, action_id, version)

    def pca_basis(self, action: str, version: int | None = None) -> PcaBasis | None:
        """The action's basis of that version (default: its latest; None if it has none)."""
        with self._read() as db:
            action_id = self._action_id(db, action)
            if version is None:
                version = db.execute("SELECT max(version) FROM pca_bases WHERE action_id = ?",
                                     (action_id,)).fetchone()[0]
                if version is None:
                    return None
            return self._pca_basis(db, action, action_id, version)

    # -- classifiers ---------------------------------------------------------------------
    def record_classifier(self, action: str, *, hyperparameters: Mapping[str, Any], trained_on_labels: int,
                          kind: str = "rbf_svm", basis_version: int | None = None) -> ClassifierRecord:
        """A trained classifier's record (the next version): no model is stored, it is rebuilt
        from labels 1..trained_on_labels with these hyperparameters (gamma, C, ...)."""
        for key in ("gamma", "C"):
            value = (hyperparameters or {}).get(key)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
                raise LearnerStoreError(f"the classifier's hyperparameter {key} must be a number above 0, "
                                        f"got {value!r}")
        if not isinstance(kind, str) or not FUNCTION_PATTERN.match(kind):
            raise LearnerStoreError(f"classifier kind {kind!r} is not usable, e.g. rbf_svm")
        text = _json(hyperparameters, "the classifier's hyperparameters")
        trained_on_labels = _index(trained_on_labels, "trained_on_labels (a label count)")
        basis_version = None if basis_version is None else _index(basis_version, "the PCA basis version")
        with self._write() as db:
            action_id = self._action_id(db, action)
            count = db.execute("SELECT coalesce(max(n), 0) FROM labels WHERE action_id = ?", (action_id,)).fetchone()[0]
            if not 0 <= trained_on_labels <= count:
                raise LearnerStoreError(f"action '{action}' has {count} labels: a classifier cannot be trained on "
                                        f"{trained_on_labels}")
            if basis_version is not None:
                self._basis_id(db, action, action_id, basis_version)
            version = db.execute("SELECT coalesce(max(version), 0) + 1 FROM classifiers WHERE action_id = ?",
                                 (action_id,)).fetchone()[0]
            db.execute("INSERT INTO classifiers (action_id, version, kind, hyperparameters, trained_on_labels, "
                       "basis_version, created) VALUES (?, ?, ?, ?, ?, ?, ?)",
                       (action_id, version, kind, text, int(trained_on_labels), basis_version, _now()))
            return self._classifiers(db, action, action_id, version)[0]

    def classifier(self, action: str, version: int | None = None) -> ClassifierRecord | None:
        """The record of that version (default: the latest; None if none was trained)."""
        with self._read() as db:
            action_id = self._action_id(db, action)
            found = self._classifiers(db, action, action_id, version)
            if not found and version is not None:
                raise LearnerStoreError(f"action '{action}' has no classifier version {version}")
            return found[-1] if found else None

    def classifiers(self, action: str) -> list[ClassifierRecord]:
        with self._read() as db:
            return self._classifiers(db, action, self._action_id(db, action), None)

    # -- practice poses ------------------------------------------------------------------
    def add_practice_pose(self, action: str, pose: Sequence[float]) -> PracticePose:
        """The action's next practice pose: x, y (m), yaw (rad) on the map."""
        x, y, yaw = _finite(pose, "the practice pose (x, y, yaw)", 3)
        with self._write() as db:
            action_id = self._action_id(db, action)
            order = db.execute("SELECT coalesce(max(ord), 0) + 1 FROM practice_poses WHERE action_id = ?",
                               (action_id,)).fetchone()[0]
            db.execute("INSERT INTO practice_poses (action_id, ord, x, y, yaw) VALUES (?, ?, ?, ?, ?)",
                       (action_id, order, x, y, yaw))
            return self._practice_poses(db, action, action_id, order)[0]

    def practice_poses(self, action: str) -> list[PracticePose]:
        with self._read() as db:
            return self._practice_poses(db, action, self._action_id(db, action), None)

    def finish_practice_pose(self, action: str, order: int, reason: str | None) -> PracticePose:
        """Practice from this pose stopped, and why (e.g. "converged"); None: practise from it again."""
        if reason is not None and (not isinstance(reason, str) or not reason.strip()):
            raise LearnerStoreError("say why practice from the pose stopped, e.g. 'converged'")
        with self._write() as db:
            action_id = self._action_id(db, action)
            pose_id = self._practice_pose_id(db, action, action_id, order)
            db.execute("UPDATE practice_poses SET finished = ? WHERE id = ?", (reason, pose_id))
            return self._practice_poses(db, action, action_id, order)[0]

    # -- history -------------------------------------------------------------------------
    def record_history(self, action: str, *, margin: int | None = None, stop_reason: str | None = None,
                       detail: Mapping[str, Any] | None = None, stamp: float | None = None) -> HistoryEntry:
        """Where learning stands: the label count (as committed), the margin count if known, and
        why learning stopped if it did (None: it goes on)."""
        if margin is not None and (isinstance(margin, bool) or not isinstance(margin, (int, np.integer))
                                   or margin < 0):
            raise LearnerStoreError(f"the margin count must be a whole number ≥ 0, not {margin!r}")
        if stop_reason is not None and (not isinstance(stop_reason, str) or not stop_reason.strip()):
            raise LearnerStoreError("say why learning stopped, e.g. 'converged' or 'label budget'")
        at = _stamp(stamp)
        text = _json(detail, "the history detail")
        with self._write() as db:
            action_id = self._action_id(db, action)
            labels = db.execute("SELECT coalesce(max(n), 0) FROM labels WHERE action_id = ?",
                                (action_id,)).fetchone()[0]
            db.execute("INSERT INTO history (action_id, stamp, labels, margin, stop_reason, detail) "
                       "VALUES (?, ?, ?, ?, ?, ?)",
                       (action_id, at, labels, None if margin is None else int(margin), stop_reason, text))
            return HistoryEntry(action, at, labels, None if margin is None else int(margin), stop_reason,
                                json.loads(text))

    def history(self, action: str, limit: int | None = None) -> list[HistoryEntry]:
        """The action's history, oldest first (the last `limit` entries if given)."""
        with self._read() as db:
            action_id = self._action_id(db, action)
            rows = db.execute("SELECT * FROM history WHERE action_id = ? ORDER BY id DESC LIMIT ?",
                              (action_id, -1 if limit is None else limit)).fetchall()
        return [HistoryEntry(action, r["stamp"], r["labels"], r["margin"], r["stop_reason"], json.loads(r["detail"]))
                for r in reversed(rows)]

    def stopped(self, action: str) -> HistoryEntry | None:
        """The latest history entry if it says learning stopped (converged, budget, ...); else None."""
        last = self.history(action, limit=1)
        return last[0] if last and last[0].stop_reason is not None else None

    # -- upkeep --------------------------------------------------------------------------
    def vacuum_orphans(self, min_age_s: float = ORPHAN_AGE_S) -> list[Path]:
        """Removes image files no scan references (a learner killed between writing an image and
        its scan row) and temporary files of interrupted writes, older than `min_age_s` (younger
        ones may belong to a scan another process is adding). Returns what was removed."""
        with self._read() as db:
            referenced = {r[0] for r in db.execute("SELECT file FROM scan_images")}
        removed = []
        now = time.time()
        for path in sorted(self.images.rglob("*")) if self.images.is_dir() else []:
            if not path.is_file() or path.relative_to(self.images).as_posix() in referenced:
                continue
            try:
                if now - path.stat().st_mtime >= min_age_s:
                    path.unlink()
                    removed.append(path)
            except FileNotFoundError:
                continue
        return removed

    def check(self, images: bool = True) -> list[str]:
        """What is wrong with the database (SQLite's integrity and foreign key checks) and, if
        asked, with its image files (missing, or not the size written); empty when all is well."""
        with self._read() as db:
            problems = [r[0] for r in db.execute("PRAGMA integrity_check") if r[0] != "ok"]
            problems += [f"{r[0]} row {r[1]} refers to a missing {r[2]} row" for r in
                         db.execute("PRAGMA foreign_key_check")]
            files = (db.execute("SELECT scan_id, file, size FROM scan_images ORDER BY scan_id").fetchall()
                     if images else [])
        for scan_id, file, size in files:
            path = self.images / file
            try:
                actual = path.stat().st_size
            except FileNotFoundError:
                problems.append(f"scan {scan_id}'s image {path} is missing")
                continue
            if actual != size:
                problems.append(f"scan {scan_id}'s image {path} has {actual} bytes, not the {size} written")
        return problems

    # -- internals -----------------------------------------------------------------------
    def _connection(self) -> sqlite3.Connection:
        with self._lock:
            if self._closed:
                raise LearnerStoreError(f"the learner database {self.path} was closed")
        db = getattr(self._local, "db", None)
        if db is None:
            db = self._open()
            with self._lock:
                self._connections.append(db)
            self._local.db = db
        return db

    @contextmanager
    def _write(self) -> Iterator[sqlite3.Connection]:
        """One write transaction: taken at the start (no other writer meanwhile), committed on
        success, rolled back on any error."""
        with self._transaction("BEGIN IMMEDIATE") as db:
            yield db

    @contextmanager
    def _read(self) -> Iterator[sqlite3.Connection]:
        """A read transaction: one consistent snapshot of committed data."""
        with self._transaction("BEGIN") as db:
            yield db

    @contextmanager
    def _transaction(self, begin: str) -> Iterator[sqlite3.Connection]:
        db = self._connection()
        if db.in_transaction:
            raise RuntimeError("LearnerStore transactions do not nest")
        try:
            db.execute(begin)
            try:
                yield db
            except BaseException:
                if db.in_transaction:
                    db.execute("ROLLBACK")
                raise
            db.execute("COMMIT")
        except sqlite3.Error as err:
            if db.in_transaction:
                db.execute("ROLLBACK")
            raise self._error(err) from err

    def _error(self, err: sqlite3.Error) -> LearnerStoreError:
        if isinstance(err, sqlite3.OperationalError) and "locked" in str(err):
            return LearnerStoreError(f"the learner database {self.path} stayed busy for {BUSY_TIMEOUT_S:g} s "
                                     f"(another process is writing it): try again")
        return LearnerStoreError(f"the learner database {self.path} cannot be used ({err}); "
                                 f"move it away to start afresh")

    def _open(self) -> sqlite3.Connection:
        try:
            db = sqlite3.connect(self.path, timeout=BUSY_TIMEOUT_S, isolation_level=None, check_same_thread=False)
        except sqlite3.Error as err:
            raise self._error(err) from err
        try:
            db.row_factory = sqlite3.Row
            mode = db.execute("PRAGMA journal_mode=WAL").fetchone()[0]
            if mode.lower() != "wal":
                raise LearnerStoreError(f"the learner database {self.path} cannot use a write-ahead log "
                                        f"(journal mode {mode}): keep ROSCO_HOME on a local disk")
            db.execute("PRAGMA synchronous=FULL")
            db.execute("PRAGMA foreign_keys=ON")
            for begin in ("BEGIN", "BEGIN IMMEDIATE"):    # a reader of a current database takes no write lock
                db.execute(begin)
                try:
                    ready = self._create(db, write=begin != "BEGIN")
                except BaseException:
                    db.execute("ROLLBACK")
                    raise
                db.execute("COMMIT")
                if ready:
                    break
        except sqlite3.Error as err:
            db.close()
            raise self._error(err) from err
        except BaseException:
            db.close()
            raise
        return db

    def _create(self, db: sqlite3.Connection, write: bool) -> bool:
        """The schema on first use (if `write`); refuses a database of a newer ROSCo, or not the
        learner's. True when the database is ready."""
        tables = {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        if "meta" in tables:
            row = db.execute("SELECT value FROM meta WHERE key = 'schema'").fetchone()
            version = int(row[0]) if row and str(row[0]).isdigit() else None
            if version is None:
                raise LearnerStoreError(f"{self.path} is not a learner database (no schema version): move it away")
            if version > SCHEMA_VERSION:
                raise LearnerStoreError(f"the learner database {self.path} has schema {version}, newer than this "
                                        f"ROSCo's {SCHEMA_VERSION}: update ROSCo, or move the database away")
            missing = [t for t in _TABLES if t not in tables]
            if missing:
                raise LearnerStoreError(f"the learner database {self.path} lacks its table(s) {', '.join(missing)}: "
                                        f"move it away to start afresh")
            if version == SCHEMA_VERSION:
                return True
            if not write:
                return False
            # 1 -> 2: every action made before practised with the margin rule.
            db.execute("ALTER TABLE actions ADD COLUMN query TEXT NOT NULL DEFAULT 'active' "
                       "CHECK (query IN ('active', 'random'))")
            db.execute("UPDATE meta SET value = ? WHERE key = 'schema'", (str(SCHEMA_VERSION),))
            return True
        if tables:
            raise LearnerStoreError(f"{self.path} is not a learner database (it has tables "
                                    f"{', '.join(sorted(tables))}): move it away")
        if not write:
            return False
        for statement in filter(str.strip, _SCHEMA.split(";")):
            db.execute(statement)
        db.executemany("INSERT INTO meta VALUES (?, ?)",
                       [("schema", str(SCHEMA_VERSION)), ("home", self.home), ("created", _now())])
        return True

    def _action_id(self, db: sqlite3.Connection, name: str) -> int:
        row = db.execute("SELECT id FROM actions WHERE name = ?", (name,)).fetchone()
        if row is None:
            known = [r[0] for r in db.execute("SELECT name FROM actions ORDER BY name")]
            close = difflib.get_close_matches(str(name), known, n=3, cutoff=0.5)
            hint = (f"; did you mean {', '.join(repr(c) for c in close)}?" if close else
                    f"; known: {', '.join(known)}" if known else "; it has none yet")
            raise LearnerStoreError(f"no learning action named '{name}' in home '{self.home}' ({self.path}){hint}")
        return row[0]

    def _action(self, db: sqlite3.Connection, name: str) -> Action:
        self._action_id(db, name)
        return _row_to_action(db.execute("SELECT * FROM actions WHERE name = ?", (name,)).fetchone())

    def _scan_row(self, db: sqlite3.Connection, scan_id: int, columns: str) -> sqlite3.Row:
        row = None
        if isinstance(scan_id, (int, np.integer)) and not isinstance(scan_id, bool):
            row = db.execute(f"SELECT {columns} FROM scans WHERE id = ?", (int(scan_id),)).fetchone()
        if row is None:
            raise LearnerStoreError(f"no scan {scan_id!r} in the learner database {self.path}")
        return row

    def _scan(self, db: sqlite3.Connection, scan_id: int) -> Scan:
        row = db.execute(
            "SELECT s.id, a.name, s.stamp, s.candidates, s.feature_dim, s.basis_version, p.ord, "
            "s.base_x, s.base_y, s.base_yaw, s.pixels IS NOT NULL AS has_pixels "
            "FROM scans s JOIN actions a ON a.id = s.action_id "
            "LEFT JOIN practice_poses p ON p.id = s.practice_pose_id WHERE s.id = ?", (scan_id,)).fetchone()
        if row is None:
            raise LearnerStoreError(f"no scan {scan_id!r} in the learner database {self.path}")
        images = {r[0]: r[1] for r in db.execute("SELECT name, file FROM scan_images WHERE scan_id = ? ORDER BY name",
                                                 (scan_id,))}
        base = None if row["base_x"] is None else (row["base_x"], row["base_y"], row["base_yaw"])
        return Scan(row["id"], row["name"], row["stamp"], row["candidates"], row["feature_dim"], row["basis_version"],
                    row["ord"], base, images, bool(row["has_pixels"]))

    def _practice_pose_id(self, db: sqlite3.Connection, action: str, action_id: int, order: int) -> int:
        row = db.execute("SELECT id FROM practice_poses WHERE action_id = ? AND ord = ?",
                         (action_id, order)).fetchone()
        if row is None:
            count = db.execute("SELECT count(*) FROM practice_poses WHERE action_id = ?", (action_id,)).fetchone()[0]
            raise LearnerStoreError(f"action '{action}' has no practice pose {order!r}: "
                                    f"{f'it has 1..{count}' if count else 'it has none yet'}")
        return row[0]

    def _practice_poses(self, db: sqlite3.Connection, action: str, action_id: int,
                        order: int | None) -> list[PracticePose]:
        rows = db.execute("SELECT * FROM practice_poses WHERE action_id = ? AND (? IS NULL OR ord = ?) ORDER BY ord",
                          (action_id, order, order)).fetchall()
        return [PracticePose(action, r["ord"], (r["x"], r["y"], r["yaw"]), r["visits"], r["labels_this_view"],
                             r["finished"]) for r in rows]

    def _basis_id(self, db: sqlite3.Connection, action: str, action_id: int, version: int) -> int:
        row = db.execute("SELECT id FROM pca_bases WHERE action_id = ? AND version = ?",
                         (action_id, version)).fetchone()
        if row is None:
            known = [r[0] for r in db.execute("SELECT version FROM pca_bases WHERE action_id = ? ORDER BY version",
                                              (action_id,))]
            raise LearnerStoreError(f"action '{action}' has no PCA basis version {version!r}"
                                    f"{': it has ' + ', '.join(map(str, known)) if known else ': it has none yet'}")
        return row[0]

    def _pca_basis(self, db: sqlite3.Connection, action: str, action_id: int, version: int) -> PcaBasis:
        basis_id = self._basis_id(db, action, action_id, version)
        scan = db.execute("SELECT fitted_on_scan_id FROM pca_bases WHERE id = ?", (basis_id,)).fetchone()[0]
        arrays = {}
        for r in db.execute("SELECT name, dtype, rows, cols, data FROM pca_arrays WHERE basis_id = ?", (basis_id,)):
            shape = (r["rows"],) if r["cols"] is None else (r["rows"], r["cols"])
            arrays[r["name"]] = _unblob(r["data"], BASIS_DTYPES[r["dtype"]], shape)
        return PcaBasis(arrays["mean"], arrays["scale"], arrays["components"], arrays.get("low"), arrays.get("high"),
                        version, scan)

    def _classifiers(self, db: sqlite3.Connection, action: str, action_id: int,
                     version: int | None) -> list[ClassifierRecord]:
        rows = db.execute("SELECT * FROM classifiers WHERE action_id = ? AND (? IS NULL OR version = ?) "
                          "ORDER BY version", (action_id, version, version)).fetchall()
        return [ClassifierRecord(action, r["version"], r["kind"], json.loads(r["hyperparameters"]),
                                 r["trained_on_labels"], r["basis_version"], r["created"]) for r in rows]


def _row_to_action(row: sqlite3.Row) -> Action:
    return Action(row["name"], row["deployment"], row["behavior"], row["verification"],
                  json.loads(row["verification_params"]), (row["seed_x"], row["seed_y"], row["seed_z"]),
                  row["seed_frame"], row["complement"], row["created"], row["updated"], row["query"])


def _row_to_label(row: sqlite3.Row, action: str) -> Label:
    return Label(row["n"], action, row["scan_id"], row["candidate"], (row["x"], row["y"], row["z"]), row["label"],
                 row["source"], row["stamp"], json.loads(row["reading"]))


def open_store(home: str) -> LearnerStore:
    """The home's store, if it has one: opening a store creates it, and a mistyped --home should
    not leave an empty database behind."""
    check_name(home, "home name")
    root = rosco_home() / "learning"
    path = root / home / DATABASE_FILE
    if not path.is_file():
        homes = sorted(p.parent.name for p in root.glob(f"*/{DATABASE_FILE}"))
        hint = (f"homes with one: {', '.join(homes)}: pass --home NAME" if homes else
                f"nothing has been learned under $ROSCO_HOME ({rosco_home()}) yet: practise first: "
                f"`rosco learn practice ACTION`")
        raise UserError(f"home '{home}' has no learner store ({path}); {hint}")
    return LearnerStore(home)


def check_action(store: LearnerStore, action: str) -> None:
    """A one-line error naming the action, the home and the actions it does have."""
    known = [a.name for a in store.actions()]
    if action in known:
        return
    if not known:
        raise UserError(f"no learning action '{action}' in home '{store.home}': it has none yet: "
                        f"create one with `rosco learn init`, or pass --home")
    close = difflib.get_close_matches(action, known, n=1, cutoff=0.5)
    guess = f"did you mean '{close[0]}'? " if close else ""
    raise UserError(f"no learning action '{action}' in home '{store.home}': {guess}known: {', '.join(known)} "
                    f"(or pass --home)")
