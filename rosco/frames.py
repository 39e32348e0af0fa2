"""A tf-like frame tree over LCM: transforms published by the processes that own them.

Every process can look up any frame in any other at a time (`TransformBuffer.lookup`). Each
edge (parent -> child) is published on `tf` by its owner: robot links from joint states
(services/robot_state), odom -> base_footprint from odometry, map -> odom from localization,
and named frames made at run time (frozen, origin, tag, face, task frames), which are
published with `is_static` set: they keep their last known pose however old it is.
Errors say what is wrong: an unknown frame (with the closest names), a stale edge, or two
frames in different trees.
"""
from __future__ import annotations

import bisect
import difflib
import threading
from collections import deque
from dataclasses import dataclass, field

import numpy as np
from lcmtypes import tf_t, transform_t
from scipy.spatial.transform import Rotation, Slerp

from rosco.bus import Bus
from rosco.clock import Clock
from rosco.errors import UserError

TF_CHANNEL = "tf"
HISTORY_S = 10.0          # how far back a lookup at a past time can go
MAX_AGE_S = 1.0           # a non-static edge older than this (clock time) is stale
JUMP_BACK_S = 1.0         # a stamp this much older than an edge's newest is a clock jump, not disorder
KEEPALIVE_S = 0.2         # an edge that holds still is re-sent this often: well inside MAX_AGE_S
MOVED_M = 1e-6            # an edge that moved less than this (and MOVED_RAD) did not move
MOVED_RAD = 1e-6


class FrameError(UserError):
    """A lookup that cannot be answered; the message says which frame and why."""


class StaleFrameError(FrameError):
    """The frames are known and connected, but an edge between them has not been heard lately:
    its publisher may only lag (a loaded machine), so waiting a little can help."""


@dataclass(frozen=True)
class Transform:
    """A rigid transform: `rotation` then `translation` (metres), parent <- child."""

    translation: np.ndarray
    rotation: Rotation

    @classmethod
    def identity(cls) -> "Transform":
        return cls(np.zeros(3), Rotation.identity())

    @classmethod
    def from_xyz_quat(cls, xyz, quat_xyzw) -> "Transform":
        return cls(np.asarray(xyz, dtype=float), Rotation.from_quat(quat_xyzw))

    @classmethod
    def from_matrix(cls, matrix: np.ndarray) -> "Transform":
        return cls(np.asarray(matrix[:3, 3], dtype=float), Rotation.from_matrix(matrix[:3, :3]))

    def __mul__(self, other: "Transform") -> "Transform":
        return Transform(self.translation + self.rotation.apply(other.translation), self.rotation * other.rotation)

    def inverse(self) -> "Transform":
        inv = self.rotation.inv()
        return Transform(-inv.apply(self.translation), inv)

    def apply(self, points: np.ndarray) -> np.ndarray:
        return self.rotation.apply(points) + self.translation

    @property
    def quat(self) -> np.ndarray:
        """(x, y, z, w), as on the wire."""
        return self.rotation.as_quat()

    def matrix(self) -> np.ndarray:
        out = np.eye(4)
        out[:3, :3], out[:3, 3] = self.rotation.as_matrix(), self.translation
        return out


# A transform as it came off the wire, (xyz, quat_xyzw): most edges are never looked up,
# so a Transform (a scipy Rotation) is built only when one is.
Raw = tuple[list[float], list[float]]


def _transform(value: Transform | Raw) -> Transform:
    return value if isinstance(value, Transform) else Transform.from_xyz_quat(*value)


@dataclass
class _Edge:
    parent: str
    is_static: bool
    stamps: deque = field(default_factory=deque)     # clock seconds, increasing
    values: deque = field(default_factory=deque)     # Transform or Raw, parent <- child


class TransformBuffer:
    """Listens to `tf` and answers lookups between any two frames of one tree."""

    def __init__(self, bus: Bus, clock: Clock, history_s: float = HISTORY_S,
                 max_age_s: float = MAX_AGE_S) -> None:
        self.clock, self.history_s, self.max_age_s = clock, history_s, max_age_s
        self._edges: dict[str, _Edge] = {}
        self._lock = threading.Lock()
        self._sub = bus.subscribe(TF_CHANNEL, tf_t, self._on_tf)
        self._bus = bus

    def close(self) -> None:
        self._bus.unsubscribe(self._sub)

    def _on_tf(self, msg: tf_t) -> None:
        for t in msg.transforms:
            self.add(t.header.frame_id, t.child_frame_id, t.header.utime / 1e6,
                     (t.translation, t.rotation), t.is_static)

    def add(self, parent: str, child: str, stamp: float, transform: Transform | Raw,
            is_static: bool = False) -> None:
        if not parent or not child or parent == child:
            return
        with self._lock:
            edge = self._edges.get(child)
            if edge is None or edge.parent != parent or edge.is_static != is_static:
                edge = self._edges[child] = _Edge(parent, is_static)
            if is_static:
                edge.stamps.clear()
                edge.values.clear()
            elif edge.stamps and stamp < edge.stamps[-1]:
                if stamp >= edge.stamps[-1] - JUMP_BACK_S:
                    return  # out of order; keep history monotonic
                # The publisher's clock jumped back: wall time until the sim clock was heard (the
                # auto clock), a restarted simulator, a replay. Start the edge anew, as ROS tf
                # does; kept, one early wall-clock stamp made every later message "out of order"
                # and froze map -> odom at its first value for the whole run (2026-12-20).
                edge.stamps.clear()
                edge.values.clear()
            edge.stamps.append(stamp)
            edge.values.append(transform)
            while not is_static and edge.stamps and edge.stamps[0] < stamp - self.history_s:
                edge.stamps.popleft()
                edge.values.popleft()

    def frames(self) -> dict[str, tuple[str, float, bool]]:
        """child -> (parent, newest stamp, is_static)."""
        with self._lock:
            return {c: (e.parent, e.stamps[-1], e.is_static) for c, e in self._edges.items() if e.stamps}

    def can_transform(self, target: str, source: str, time: float | None = None, hold: bool = True) -> bool:
        try:
            self._lookup(target, source, time, hold)
        except FrameError:
            return False
        return True

    def wait_for(self, target: str, source: str, timeout: float) -> bool:
        return self.clock.wait_until(lambda: self.can_transform(target, source), timeout)

    def lookup(self, target: str, source: str, time: float | None = None, wait_s: float = 0.0,
               hold: bool = True) -> Transform:
        """The pose of `source` in `target` (target <- source), at `time` or the newest.

        A `time` after an edge's newest stamp gets that newest value if it is not stale (`hold`);
        with hold=False only an edge heard at or after `time` answers (interpolated), so what
        moved meanwhile is not placed where it was: a camera image's pose on a turning base.
        With `wait_s`, a stale edge, or a frame not heard of yet (one just published by another
        process), is waited for up to that long (clock time) before the error; never on the bus's
        handler thread, which is what delivers the edges."""
        try:
            return self._lookup(target, source, time, hold)
        except FrameError:
            if wait_s <= 0 or self._bus.on_handler_thread():
                raise
            if not self.clock.wait_until(lambda: self.can_transform(target, source, time, hold), wait_s):
                raise
            return self._lookup(target, source, time, hold)

    def _lookup(self, target: str, source: str, time: float | None, hold: bool = True) -> Transform:
        if target == source:
            return Transform.identity()
        with self._lock:
            up_source = self._chain(source)
            up_target = self._chain(target)
            common = next((f for f, _ in up_source if f in {g for g, _ in up_target}), None)
            if common is None:
                raise FrameError(f"frames '{target}' and '{source}' are not connected: '{source}' leads up "
                                 f"to '{up_source[-1][0]}', '{target}' to '{up_target[-1][0]}'")
            now = self.clock.now()
            to_common = self._compose(up_source, common, time, now, hold)
            target_to_common = self._compose(up_target, common, time, now, hold)
        return target_to_common.inverse() * to_common

    def _chain(self, frame: str) -> list[tuple[str, _Edge | None]]:
        """[(frame, edge to its parent), (parent, ...), ..., (root, None)]."""
        if frame not in self._edges and not any(e.parent == frame for e in self._edges.values()):
            known = sorted(set(self._edges) | {e.parent for e in self._edges.values()})
            close = difflib.get_close_matches(frame, known, n=3)
            hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else \
                f"; known frames: {', '.join(known[:12])}{' ...' if len(known) > 12 else ''}"
            raise FrameError(f"unknown frame '{frame}'{hint}")
        chain, seen = [], set()
        while frame in self._edges and frame not in seen:
            seen.add(frame)
            edge = self._edges[frame]
            chain.append((frame, edge))
            frame = edge.parent
        chain.append((frame, None))
        return chain

    def _compose(self, chain: list[tuple[str, _Edge | None]], until: str, time: float | None,
                 now: float, hold: bool) -> Transform:
        """common <- chain[0] frame."""
        result = Transform.identity()
        for frame, edge in chain:
            if frame == until:
                return result
            result = self._at(frame, edge, time, now, hold) * result
        return result

    def _at(self, child: str, edge: _Edge, time: float | None, now: float, hold: bool) -> Transform:
        if edge.is_static:
            return _transform(edge.values[-1])
        newest = edge.stamps[-1]
        if time is None:
            if now - newest > self.max_age_s:
                raise StaleFrameError(f"the transform {edge.parent} -> {child} is stale: last heard "
                                 f"{now - newest:.2f} s ago (is the process that publishes it running?)")
            return _transform(edge.values[-1])
        if time > newest + 1e-6:
            if not hold:
                raise StaleFrameError(f"no transform {edge.parent} -> {child} at t={time:.3f} yet: newest is "
                                      f"{time - newest:.2f} s older")
            if time - newest > self.max_age_s:
                raise StaleFrameError(f"no transform {edge.parent} -> {child} at t={time:.3f}: newest is "
                                 f"{time - newest:.2f} s older")
            return _transform(edge.values[-1])
        if time < edge.stamps[0]:
            raise FrameError(f"no transform {edge.parent} -> {child} at t={time:.3f}: history starts at "
                             f"t={edge.stamps[0]:.3f}")
        i = bisect.bisect_left(edge.stamps, time)
        if edge.stamps[i] == time or i == 0:
            return _transform(edge.values[i])
        t0, t1 = edge.stamps[i - 1], edge.stamps[i]
        a, b = _transform(edge.values[i - 1]), _transform(edge.values[i])
        w = (time - t0) / (t1 - t0)
        rotation = Slerp([0.0, 1.0], Rotation.concatenate([a.rotation, b.rotation]))([w])[0]
        return Transform(a.translation + w * (b.translation - a.translation), rotation)


class ChangedEdges:
    """Which of N edges to send at a tick: those that moved since they were last sent, and those
    due for a keep-alive.

    An edge that starts moving after holding still is sent twice: its held value stamped at
    the previous tick, then the new one, so a listener interpolating between two messages
    never blends the still period with the motion.
    """

    def __init__(self, n: int, keepalive_s: float = KEEPALIVE_S) -> None:
        self.keepalive_s = keepalive_s
        self._sent_xyz = np.full((n, 3), np.nan)
        self._sent_quat = np.full((n, 4), np.nan)
        self._sent_at = np.full(n, -np.inf)
        self._last: tuple[float, np.ndarray, np.ndarray] | None = None   # the previous tick

    def select(self, stamp: float, xyz: np.ndarray, quat: np.ndarray) -> list[tuple[int, float, np.ndarray, np.ndarray]]:
        """(edge index, stamp, translation, quaternion) to send now, in order."""
        cos_half = np.abs(np.einsum("ij,ij->i", quat, self._sent_quat))
        moved = ~((np.linalg.norm(xyz - self._sent_xyz, axis=1) <= MOVED_M) & (cos_half >= np.cos(MOVED_RAD / 2)))
        due = moved | (stamp - self._sent_at >= self.keepalive_s)
        out = []
        if self._last is not None:
            last_stamp, last_xyz, last_quat = self._last
            for i in np.flatnonzero(moved & np.isfinite(self._sent_at) & (self._sent_at < last_stamp)):
                out.append((int(i), last_stamp, last_xyz[i], last_quat[i]))
        for i in np.flatnonzero(due):
            out.append((int(i), stamp, xyz[i], quat[i]))
        self._sent_xyz[moved], self._sent_quat[moved] = xyz[moved], quat[moved]
        self._sent_at[due] = stamp
        self._last = (stamp, xyz, quat)
        return out


def transform_msg(parent: str, child: str, utime: int, transform: Transform,
                  is_static: bool = False) -> transform_t:
    msg = transform_t()
    msg.header.utime, msg.header.frame_id, msg.child_frame_id = utime, parent, child
    msg.translation = [float(v) for v in transform.translation]
    msg.rotation = [float(v) for v in transform.quat]
    msg.is_static = is_static
    return msg


def publish_transforms(bus: Bus, transforms: list[transform_t]) -> None:
    msg = tf_t()
    msg.transforms, msg.n = transforms, len(transforms)
    bus.publish(TF_CHANNEL, msg)
