"""The perception process: tags, faces and RGB-D snapshots from the head cameras, as actions and
as named frames on tf.

Every image comes from the bridge's `camera/snapshot` action (a real robot's driver would
stream; the simulator renders only what is asked for, ~0.1 s of its time per 640x480 view).
A capture carries the camera's pose in base_footprint; composed with odom -> base_footprint
at the capture time it places what was seen in the fixed frame (odom), so a tag or face frame
stays where it was when the head or the base turns away. Named frames are published as static
edges and re-published every second, so late listeners get them and they never go stale.

Perception looks only when asked (a render costs the simulator ~0.1 s, a real camera driver
its bandwidth): `perception/detect_tags` looks now, with the high-resolution camera too when
tags are small; and while a watch on `perception/watch_tags` is alive (someone needs live tag
frames), it looks at its declared rate, --tag-hz of sim time. Task frames (`task_<deployment>`)
hang from their tag's frame and follow the home's deployment store, re-read when it changed.
"""
from __future__ import annotations

import argparse
import math
import re
import threading
from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial.transform import Rotation

from homes.deployments import DeploymentError, DeploymentStore, tag_frame, task_frame_edges
from lcmtypes import (
    detect_face_goal_t,
    detect_face_result_t,
    detect_tags_goal_t,
    detect_tags_result_t,
    header_t,
    pose_t,
    rgbd_snapshot_goal_t,
    rgbd_snapshot_result_t,
    snapshot_goal_t,
    snapshot_result_t,
    tag_detection_t,
    tag_detections_t,
    watch_tags_t,
)
from pr2_description import BASE_FRAME, HEAD_CAMERA_FRAME
from rosco.actions import ActionClient, ActionServer, GoalStatus, ServerGoalHandle
from rosco.bus import Bus, RateLimitedWarning
from rosco.channels import DETECT_FACE, DETECT_TAGS, RGBD_SNAPSHOT, SNAPSHOT, WATCH_TAGS_CHANNEL
from rosco.clock import Clock
from rosco.errors import UserError
from rosco.frames import FrameError, StaleFrameError, Transform, TransformBuffer, publish_transforms, transform_msg
from rosco.images import decode_depth, decode_rgb, encode_cloud
from rosco.process import ProcessContext
from services.perception.cloud import cloud_in_frame
from services.perception.faces import FaceDetector
from services.perception.tags import DEFAULT_TAG_SIZE_M, TagDetector, TagPose, reproject_pixels

TAGS_CHANNEL = "perception/tags"
# Tags and faces hang from the first of these on tf. The map first: a tag seen an hour ago is
# still where it was on the map, while odometry drifts (1.9 deg of heading in 10 min of
# practice, 2026-12-20) and a look that misses the tag keeps its old frame. Odom without a
# localizer (a set with no base service).
DEFAULT_FIXED_FRAMES = ("map", "odom")
DEFAULT_TAG_HZ = 1.0            # looks per sim second while a watch is alive
MAX_WATCH_S = 3600.0
REPUBLISH_HZ = 1.0
CAPTURE_TIMEOUT_S = 15.0        # a 1280x960 render takes ~0.4 s; a busy bridge, more
SNAPSHOT_LOST_TIMEOUT_S = 5.0
TF_WAIT_S = 3.0                 # for odom -> base_footprint to reach a capture's time (it paused 2.4 s
                                # under load on 2 cores, 2026-12-20)
SMALL_TAG_PX = 40.0             # smaller than this at 640x480 (farther than ~1.3 m): look again at 1280x960
DEFAULT_STRIDE = 2
MAX_STRIDE = 16
MAX_TIMEOUT_S = 600.0
RETRY_PAUSE_S = 0.1             # between looks, so a long search leaves the bridge time to step
REGISTERED_WITHIN_M = 1e-3      # two captures this close (and 0.1°) share one depth image
REGISTERED_WITHIN_RAD = math.radians(0.1)
FRAME_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_./-]{0,62}$")


def pose_msg(transform: Transform) -> pose_t:
    msg = pose_t()
    msg.position = [float(v) for v in transform.translation]
    msg.orientation = [float(v) for v in transform.quat]
    return msg


def pose_transform(msg: pose_t) -> Transform:
    return Transform.from_xyz_quat(msg.position, msg.orientation)


class CaptureError(RuntimeError):
    """The camera did not deliver an image."""


@dataclass(frozen=True)
class Capture:
    """One decoded snapshot with where the camera was: in base_footprint, and base in the fixed frame."""

    raw: snapshot_result_t
    stamp: float                          # clock seconds at capture
    rgb: np.ndarray
    depth_m: np.ndarray | None
    K: np.ndarray
    camera_in_base: Transform
    fixed_from_base: Transform | None     # None: no fixed frame was on tf at capture
    fixed_frame: str = ""                 # the frame fixed_from_base is in

    @property
    def fixed_from_camera(self) -> Transform | None:
        return None if self.fixed_from_base is None else self.fixed_from_base * self.camera_in_base

    def registered_with(self, other: "Capture") -> bool:
        """Both from the same camera pose (the robot held still): one's depth serves the other."""
        pairs = [(self.camera_in_base, other.camera_in_base)]
        if self.fixed_from_base is not None and other.fixed_from_base is not None \
                and self.fixed_frame == other.fixed_frame:
            pairs.append((self.fixed_from_base, other.fixed_from_base))
        return all(np.linalg.norm(a.translation - b.translation) <= REGISTERED_WITHIN_M
                   and (a.rotation.inv() * b.rotation).magnitude() <= REGISTERED_WITHIN_RAD for a, b in pairs)


class Cameras:
    """Snapshots from the bridge, one at a time, placed in the fixed frame by tf."""

    def __init__(self, bus: Bus, clock: Clock, tf: TransformBuffer, fixed_frames: tuple[str, ...]) -> None:
        self.clock, self.tf, self.fixed_frames = clock, tf, fixed_frames
        # The bridge renders in its physics thread without releasing the GIL, so its status
        # heartbeat pauses for a whole render (a wide 1280x960 view: up to ~1 s on a busy host).
        self._client = ActionClient(bus, clock, SNAPSHOT, lost_timeout=SNAPSHOT_LOST_TIMEOUT_S)
        self._lock = threading.Lock()

    def capture(self, camera: str, with_depth: bool) -> Capture:
        goal = snapshot_goal_t()
        goal.camera, goal.with_depth = camera, with_depth
        with self._lock:
            try:
                handle = self._client.call(goal, timeout=CAPTURE_TIMEOUT_S, server_timeout=2.0)
            except UserError as err:
                raise CaptureError(str(err)) from err
        if handle.status is not GoalStatus.SUCCEEDED or handle.result is None:
            raise CaptureError(f"camera/snapshot of {camera} ended {handle.status.name if handle.status else 'LOST'}"
                               f"{': ' + handle.text if handle.text else ''}")
        raw: snapshot_result_t = handle.result
        if with_depth and not raw.has_depth:
            raise CaptureError(f"camera/snapshot of {camera} came without the depth asked for")
        stamp = raw.rgb.header.utime / 1e6
        depth = decode_depth(bytes(raw.depth.data)) if raw.has_depth else None
        frame, fixed_from_base = self.base_at(stamp) or ("", None)
        return Capture(raw, stamp, decode_rgb(bytes(raw.rgb.data)), depth, np.array(raw.rgb.info.K).reshape(3, 3),
                       pose_transform(raw.rgb.camera_pose), fixed_from_base, frame)

    def base_at(self, stamp: float) -> tuple[str, Transform] | None:
        """(fixed frame, fixed <- base_footprint) at the capture: the first fixed frame on tf, once
        tf has heard it at or after `stamp` (odometry lags behind under load; the newest pose
        before the image would place a turning robot's view where it no longer was)."""
        known = self.tf.frames()
        for frame in self.fixed_frames:
            if frame not in known and not any(parent == frame for parent, _, _ in known.values()):
                continue
            try:
                return frame, self.tf.lookup(frame, BASE_FRAME, stamp, wait_s=TF_WAIT_S, hold=False)
            except FrameError:
                continue
        return None

    def close(self) -> None:
        self._client.close()


class NamedFrames:
    """Frames this process made (tags, faces, task frames): static edges, re-published."""

    def __init__(self, bus: Bus, clock: Clock) -> None:
        self.bus, self.clock = bus, clock
        self._edges: dict[str, tuple[str, Transform]] = {}
        self._lock = threading.Lock()

    def set(self, child: str, parent: str, transform: Transform, publish: bool = True) -> None:
        """Makes or moves a frame; published now unless the caller publishes them all next."""
        with self._lock:
            self._edges[child] = (parent, transform)
        if publish:
            self._publish([(child, parent, transform)])

    def drop(self, child: str) -> None:
        """Stop re-publishing it (listeners keep the last pose they heard: tf has no delete)."""
        with self._lock:
            self._edges.pop(child, None)

    def owns(self, child: str) -> bool:
        with self._lock:
            return child in self._edges

    def children(self) -> set[str]:
        with self._lock:
            return set(self._edges)

    def publish_all(self) -> None:
        with self._lock:
            edges = [(child, parent, t) for child, (parent, t) in self._edges.items()]
        if edges:
            self._publish(edges)

    def _publish(self, edges: list[tuple[str, str, Transform]]) -> None:
        utime = self.clock.now_utime()
        publish_transforms(self.bus, [transform_msg(parent, child, utime, t, is_static=True)
                                      for child, parent, t in edges])


class Watches:
    """Who needs live tags, until when (sim time): perception looks only while one is alive."""

    def __init__(self, clock: Clock, log) -> None:
        self.clock = clock
        self._until: dict[str, tuple[float, frozenset[int]]] = {}
        self._changed = threading.Condition()
        self._warn = RateLimitedWarning(log, period_s=30.0)

    def on_watch(self, msg: watch_tags_t) -> None:
        if not (math.isfinite(msg.duration_s) and 0 <= msg.duration_s <= MAX_WATCH_S) or not msg.requester \
                or len(msg.ids) != msg.n:
            self._warn.warn("bad-watch", f"ignored a watch_tags from {msg.requester!r}: give a requester, n ids "
                                         f"and duration_s in 0..{MAX_WATCH_S:g} s")
            return
        with self._changed:
            if msg.duration_s == 0:
                self._until.pop(msg.requester, None)
            else:
                self._until[msg.requester] = (self.clock.now() + msg.duration_s, frozenset(msg.ids))
            self._changed.notify_all()

    def wanted(self) -> frozenset[int] | None:
        """The ids the live watches ask for (empty: every tag); None when no watch is alive."""
        now = self.clock.now()
        with self._changed:
            self._until = {who: (until, ids) for who, (until, ids) in self._until.items() if until > now}
            if not self._until:
                return None
            asked = [ids for _, ids in self._until.values()]
            return frozenset() if any(not ids for ids in asked) else frozenset().union(*asked)

    def wait(self, stop: threading.Event, timeout_wall_s: float) -> None:
        """Until a watch message arrives, `stop` is set, or the timeout (wall seconds: this only
        bounds how soon a stop is seen; no work is done while nothing is watched)."""
        with self._changed:
            if not stop.is_set():
                self._changed.wait(timeout_wall_s)


class Perception:
    """The actions, the watched-tag loop and the task frames of one perception process."""

    def __init__(self, ctx: ProcessContext, home: str, fixed_frames: tuple[str, ...], tag_size_m: float) -> None:
        self.ctx, self.fixed_frames = ctx, fixed_frames
        self.tf = TransformBuffer(ctx.bus, ctx.clock)
        self.cameras = Cameras(ctx.bus, ctx.clock, self.tf, fixed_frames)
        self.frames = NamedFrames(ctx.bus, ctx.clock)
        self.tags = TagDetector(tag_size_m)
        self.faces = FaceDetector()
        self.store = DeploymentStore(home)
        self.known_tags: set[int] = set()
        self.watches = Watches(ctx.clock, ctx.log)
        ctx.bus.subscribe(WATCH_TAGS_CHANNEL, watch_tags_t, self.watches.on_watch)
        self._store_seen: tuple | None = None      # the store's signature and the tags, at the last update
        self._warn = RateLimitedWarning(ctx.log, period_s=30.0)
        self._servers = [
            ActionServer(ctx.bus, ctx.clock, DETECT_TAGS, self._execute_detect_tags,
                         validate=self._validate_detect_tags).start(),
            ActionServer(ctx.bus, ctx.clock, DETECT_FACE, self._execute_detect_face,
                         validate=self._validate_detect_face).start(),
            ActionServer(ctx.bus, ctx.clock, RGBD_SNAPSHOT, self._execute_snapshot,
                         validate=self._validate_snapshot).start(),
        ]

    def close(self) -> None:
        for server in self._servers:
            server.close()
        self.cameras.close()
        self.tf.close()

    # -- tags ----------------------------------------------------------------------------
    def look_for_tags(self, hires: bool = False, wanted: frozenset[int] = frozenset()) -> tag_detections_t:
        """One look with the RGB-D camera, and at 1280x960 too if asked, if tags are small or
        wanted ones are missing; publishes the detections and the tag frames."""
        view = self.cameras.capture("head_rgbd", with_depth=True)
        found = {t.id: t for t in self.tags.detect(view.rgb, view.K, view.depth_m)}
        camera = "head_rgbd"
        if hires or (wanted - set(found)) or any(t.side_px < SMALL_TAG_PX for t in found.values()):
            fine = self.cameras.capture("head_hires", with_depth=False)
            if fine.registered_with(view):   # else the robot moved between the two: keep the RGB-D look
                scale = fine.K[0, 0] / view.K[0, 0]
                found = {i: replace(t, corners=reproject_pixels(t.corners, view.K, fine.K), side_px=t.side_px * scale)
                         for i, t in found.items()}
                found.update({t.id: t for t in self.tags.detect(fine.rgb, fine.K, view.depth_m, view.K)})
                view, camera = fine, "head_hires"
        msg = self._detections_msg(view, camera, sorted(found.values(), key=lambda t: t.id))
        self.ctx.bus.publish(TAGS_CHANNEL, msg)
        return msg

    def _detections_msg(self, view: Capture, camera: str, tags: list[TagPose]) -> tag_detections_t:
        fixed_from_camera = view.fixed_from_camera
        if fixed_from_camera is None:
            self._warn.warn("no-fixed", f"no {' or '.join(self.fixed_frames)} -> {BASE_FRAME} on tf at capture: "
                                        f"tags are "
                                        f"reported in {BASE_FRAME} and get no frames (is robot_state running?)")
        frame = view.fixed_frame if fixed_from_camera is not None else BASE_FRAME
        to_frame = fixed_from_camera if fixed_from_camera is not None else view.camera_in_base
        msg = tag_detections_t()
        msg.header.utime, msg.header.frame_id = int(round(view.stamp * 1e6)), frame
        msg.camera, msg.camera_pose, msg.camera_in_base = camera, pose_msg(to_frame), pose_msg(view.camera_in_base)
        for tag in tags:
            pose = to_frame * tag.in_camera
            entry = tag_detection_t()
            entry.id, entry.size_m = tag.id, self.tags.size_m
            entry.pose, entry.pose_in_camera = pose_msg(pose), pose_msg(tag.in_camera)
            entry.corners = tag.corners.astype(float).tolist()
            entry.side_px, entry.reprojection_error_px = tag.side_px, tag.reprojection_error_px
            entry.depth_refined = tag.depth_refined
            msg.tags.append(entry)
            if fixed_from_camera is not None:
                self.frames.set(tag_frame(tag.id), view.fixed_frame, pose)
                self.known_tags.add(tag.id)
        msg.n = len(msg.tags)
        return msg

    def _validate_detect_tags(self, goal: detect_tags_goal_t) -> str | None:
        if len(goal.ids) != goal.n or any(not 0 <= i < 50 for i in goal.ids):
            return "ids must be DICT_4X4_50 ids, 0..49"
        return _timeout_problem(goal.timeout_s)

    def _execute_detect_tags(self, handle: ServerGoalHandle) -> detect_tags_result_t | None:
        goal: detect_tags_goal_t = handle.goal
        wanted = frozenset(goal.ids)
        deadline = self.ctx.clock.now() + goal.timeout_s
        while True:
            try:
                msg = self.look_for_tags(goal.use_hires, wanted)
            except CaptureError as err:
                handle.abort(text=str(err))
                return None
            missing = sorted(wanted - {t.id for t in msg.tags})
            if not missing or self.ctx.clock.now() >= deadline:
                break
            if not self.ctx.clock.sleep(RETRY_PAUSE_S, handle.cancel_requested):
                handle.preempted(text="detect_tags cancelled")
                return None
        result = detect_tags_result_t()
        result.detections, result.missing, result.n_missing = msg, missing, len(missing)
        return result

    def watch_loop(self, hz: float) -> None:
        """While a watch is alive, looks for tags at `hz` (sim time); else waits for one."""
        period = 1.0 / hz
        while not self.ctx.stop.is_set():
            wanted = self.watches.wanted()
            if wanted is None:
                self.watches.wait(self.ctx.stop, timeout_wall_s=1.0)
                continue
            started = self.ctx.clock.now()
            try:
                self.look_for_tags(wanted=wanted)
            except CaptureError as err:
                self._warn.warn("watch", f"watching tags: no image ({err})")
            self.ctx.clock.sleep(max(0.0, started + period - self.ctx.clock.now()), self.ctx.stop)

    # -- faces ---------------------------------------------------------------------------
    def _validate_detect_face(self, goal: detect_face_goal_t) -> str | None:
        name = goal.frame_name or "face"
        if not FRAME_NAME.match(name):
            return f"frame_name {name!r}: use letters, digits, '_', '.', '/' or '-' (at most 63), no spaces"
        if (name in self.tf.frames() and not self.frames.owns(name)) or name in (BASE_FRAME, *self.fixed_frames):
            return f"frame '{name}' already belongs to another process (e.g. a robot link): choose another name"
        if goal.orientation_frame:
            try:
                self.tf.lookup(BASE_FRAME, goal.orientation_frame)
            except FrameError as err:
                return f"orientation_frame: {err}"
        return _timeout_problem(goal.timeout_s)

    def _execute_detect_face(self, handle: ServerGoalHandle) -> detect_face_result_t | None:
        goal: detect_face_goal_t = handle.goal
        name = goal.frame_name or "face"
        deadline = self.ctx.clock.now() + goal.timeout_s
        result = detect_face_result_t()
        result.frame_name = name
        while True:
            try:
                view = self.cameras.capture("head_rgbd", with_depth=True)
            except CaptureError as err:
                handle.abort(text=str(err))
                return None
            fixed_from_camera = view.fixed_from_camera
            if fixed_from_camera is None:
                handle.abort(text=f"no {' or '.join(self.fixed_frames)} -> {BASE_FRAME} on tf: "
                                  f"is robot_state running?")
                return None
            faces = self.faces.detect(view.rgb, view.depth_m, view.K)
            if faces:
                face = faces[0]
                xyz = fixed_from_camera.apply(face.in_camera)
                rotation = self._face_orientation(view.fixed_frame, goal.orientation_frame, xyz,
                                                  fixed_from_camera.translation, view.stamp)
                self.frames.set(name, view.fixed_frame, Transform(xyz, rotation))
                result.header.frame_id = view.fixed_frame
                result.found, result.faces_seen = True, len(faces)
                result.header.utime = int(round(view.stamp * 1e6))
                result.pose = pose_msg(Transform(xyz, rotation))
                result.distance_m = float(np.linalg.norm(face.in_camera))
                result.box = list(face.box)
                return result
            if self.ctx.clock.now() >= deadline:
                result.header.utime = int(round(view.stamp * 1e6))
                return result
            if not self.ctx.clock.sleep(RETRY_PAUSE_S, handle.cancel_requested):
                handle.preempted(text="detect_face cancelled")
                return None

    def _face_orientation(self, fixed_frame: str, frame: str, face: np.ndarray, camera: np.ndarray,
                          stamp: float) -> Rotation:
        """That frame's orientation; none given: facing the camera (z toward it, y up)."""
        if frame:
            try:
                return self.tf.lookup(fixed_frame, frame, stamp).rotation
            except FrameError:
                return self.tf.lookup(fixed_frame, frame).rotation
        toward = (camera - face) * np.array([1.0, 1.0, 0.0])
        z = toward / np.linalg.norm(toward) if np.linalg.norm(toward) > 1e-6 else np.array([1.0, 0.0, 0.0])
        y = np.array([0.0, 0.0, 1.0])
        return Rotation.from_matrix(np.column_stack([np.cross(y, z), y, z]))

    # -- snapshots -----------------------------------------------------------------------
    def _validate_snapshot(self, goal: rgbd_snapshot_goal_t) -> str | None:
        if not 0 <= goal.stride <= MAX_STRIDE:
            return f"stride must be 1..{MAX_STRIDE} (0: {DEFAULT_STRIDE}), got {goal.stride}"
        if goal.frame and goal.frame not in (HEAD_CAMERA_FRAME, BASE_FRAME):
            try:
                self.tf.lookup(goal.frame, BASE_FRAME)
            except StaleFrameError:
                pass        # known, only late: placing the capture waits for it
            except FrameError as err:
                return f"frame: {err}"
        return None

    def _execute_snapshot(self, handle: ServerGoalHandle) -> rgbd_snapshot_result_t | None:
        goal: rgbd_snapshot_goal_t = handle.goal
        frame, stride = goal.frame or HEAD_CAMERA_FRAME, goal.stride or DEFAULT_STRIDE
        try:
            view = self.cameras.capture("head_rgbd", with_depth=True)
            hires = self.cameras.capture("head_hires", with_depth=False) if goal.with_hires else None
        except CaptureError as err:
            handle.abort(text=str(err))
            return None
        if frame == HEAD_CAMERA_FRAME:
            frame_from_camera = Transform.identity()
        else:
            try:
                frame_from_camera = self.tf.lookup(frame, BASE_FRAME, view.stamp, wait_s=TF_WAIT_S,
                                                   hold=False) * view.camera_in_base
            except FrameError as err:
                handle.abort(text=f"cannot place the cloud in '{frame}': {err}")
                return None
        xyz, rgb = cloud_in_frame(view.depth_m, view.K, view.rgb, stride, frame_from_camera)
        header = header_t()
        header.utime, header.frame_id = int(round(view.stamp * 1e6)), frame
        result = rgbd_snapshot_result_t()
        result.header, result.rgb, result.depth = header, view.raw.rgb, view.raw.depth
        result.has_hires = hires is not None
        if hires is not None:
            result.hires = hires.raw.rgb
        result.camera_pose, result.stride, result.n_points = pose_msg(frame_from_camera), stride, len(xyz)
        result.cloud = encode_cloud(header, xyz, rgb)
        result.cloud_size = len(result.cloud)
        return result

    # -- task frames ---------------------------------------------------------------------
    def update_task_frames(self) -> None:
        """Task frames of the deployments whose tag was seen, as the store has them now
        (published by the next publish_all); the store is read again only when it changed."""
        seen = (self.store.signature(), frozenset(self.known_tags))
        if seen == self._store_seen:
            return
        try:
            deployments = self.store.list()
        except DeploymentError as err:
            self._warn.warn("store", f"deployments: {err}")
            return
        edges = task_frame_edges(deployments, self.known_tags)
        current = {child for _, child, _ in edges}
        for child in self.frames.children():
            if child.startswith("task_") and child not in current:
                self.frames.drop(child)
        for parent, child, offset in edges:
            self.frames.set(child, parent, offset, publish=False)
        self._store_seen = seen


def _timeout_problem(timeout_s: float) -> str | None:
    if not (math.isfinite(timeout_s) and 0 <= timeout_s <= MAX_TIMEOUT_S):
        return f"timeout_s must be 0..{MAX_TIMEOUT_S:g} s, got {timeout_s}"
    return None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m services.perception", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--home", default="default", help="whose deployments give the task frames (default: default)")
    parser.add_argument("--fixed-frames", default=",".join(DEFAULT_FIXED_FRAMES), metavar="F,G",
                        help="tag and face frames hang from the first of these on tf "
                             f"(default: {','.join(DEFAULT_FIXED_FRAMES)})")
    parser.add_argument("--tag-hz", type=float, default=DEFAULT_TAG_HZ,
                        help="while someone watches tags (perception/watch_tags), look this often, sim time "
                             "(0: only for detect_tags goals; default 1)")
    parser.add_argument("--tag-size", type=float, default=DEFAULT_TAG_SIZE_M,
                        help="side of the tags' black square in metres (default 0.10)")
    args = parser.parse_args(argv)
    if args.tag_hz < 0 or not math.isfinite(args.tag_hz) or not 0 < args.tag_size < 2:
        parser.error("--tag-hz must be >= 0 and --tag-size in (0, 2) m")
    fixed_frames = tuple(f.strip() for f in args.fixed_frames.split(",") if f.strip())
    if not fixed_frames:
        parser.error("--fixed-frames: name at least one frame, e.g. map,odom")
    ctx = ProcessContext("perception")
    try:
        DeploymentStore(args.home).list()   # a broken store or shipped file: say so now, not every second
    except UserError as err:
        ctx.log.error("%s", err)
        return 2
    perception = Perception(ctx, args.home, fixed_frames, args.tag_size)
    ctx.bus.start()
    if args.tag_hz > 0:
        threading.Thread(target=perception.watch_loop, args=(args.tag_hz,), name="watch-tags", daemon=True).start()
    ctx.log.info("perception on %s: tags in %s on request%s, deployments of home '%s'", ctx.bus.url,
                 " or ".join(fixed_frames),
                 f" and every {1 / args.tag_hz:g} s while watched" if args.tag_hz > 0 else "",
                 args.home)
    rate = ctx.clock.rate(REPUBLISH_HZ)
    try:
        while rate.sleep(ctx.stop):
            perception.update_task_frames()
            perception.frames.publish_all()
    finally:
        perception.close()
        ctx.close()
    return 0
