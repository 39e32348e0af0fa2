"""How well and how fast perception sees: tag poses at 1 m and 2 m, the face frame, snapshots.

A private launched set (sim_bridge, robot_state, perception without its tag loop) on its own LCM
port. The robot drives (velocity commands steered by the evaluation-only true pose) to views of
the living room's wall tags at 1 m and 2 m, from up to 25° off their normal, and asks
`perception/detect_tags`; errors are the tag frame on tf against the true tag pose, both in
base_footprint. Then views of the seated person's face from 1.2-2 m for `perception/detect_face`,
and `perception/snapshot` round trips (request -> decoded point cloud, stride 2).

`Scene` is shared with tests/test_perception.py: true poses, driving and pointing the head,
for evaluation only.
"""
from __future__ import annotations

import json
import math
import os
import sys
import threading
import time

import numpy as np

from benchmarks import processes
from homes.deployments import tag_frame
from lcmtypes import (
    detect_face_goal_t,
    detect_tags_goal_t,
    ground_truth_t,
    joint_command_t,
    joint_state_t,
    rgbd_snapshot_goal_t,
    twist_t,
)
from pr2_description import HEAD_CAMERA_FRAME
from rosco.actions import ActionClient, GoalStatus
from rosco.bus import Bus
from rosco.channels import DETECT_FACE, DETECT_TAGS, RGBD_SNAPSHOT
from rosco.clock import Clock
from rosco.frames import FrameError, Transform, TransformBuffer
from rosco.images import decode_cloud

# Living-room wall tags the robot can face from 1-2 m, and the side of their normal (degrees)
# that keeps it clear of the room's corners.
BENCH_TAGS = {1: (-25.0, 5.0), 4: (-5.0, 25.0)}
DEFAULT_VIEWS = 4                   # per distance
DRIVE_HZ = 20.0


def rotation_error_deg(a: Transform, b: Transform) -> float:
    return math.degrees((a.rotation.inv() * b.rotation).magnitude())


class Scene:
    """The launched world seen through its evaluation-only channels (tests and benchmarks only)."""

    def __init__(self, bus: Bus, clock: Clock) -> None:
        self.bus, self.clock = bus, clock
        self.tf = TransformBuffer(bus, clock)
        self._truth: ground_truth_t | None = None
        self._joints: dict[str, float] = {}
        self._lock = threading.Lock()
        bus.subscribe("sim/ground_truth", ground_truth_t, self._on_truth)
        bus.subscribe("joint_states", joint_state_t, self._on_joints)

    def _on_truth(self, msg: ground_truth_t) -> None:
        with self._lock:
            self._truth = msg

    def _on_joints(self, msg: joint_state_t) -> None:
        with self._lock:
            self._joints = dict(zip(msg.name, msg.position))

    def wait_ready(self, timeout: float = 30.0) -> bool:
        """Sim clock, true poses and odom -> base_footprint on tf all heard."""
        deadline = time.monotonic() + timeout
        if not self.clock.wait_for_sim(timeout):
            return False
        while time.monotonic() < deadline:
            if self._truth is not None and self.tf.can_transform("odom", "base_footprint"):
                return True
            time.sleep(0.05)
        return False

    def robot(self) -> Transform:
        """world <- base_footprint, true."""
        with self._lock:
            pose = self._truth.robot_pose
        return Transform.from_xyz_quat(pose.position, pose.orientation)

    def robot_xy_yaw(self) -> tuple[float, float, float]:
        robot = self.robot()
        return float(robot.translation[0]), float(robot.translation[1]), float(robot.rotation.as_euler("xyz")[2])

    def tag(self, tag_id: int) -> Transform:
        """world <- tag_<id>, true."""
        with self._lock:
            mechanisms = list(self._truth.mechanisms)
        for entry in mechanisms:
            state = json.loads(entry.state_json)
            if isinstance(state, dict) and state.get("id") == tag_id and "quat" in state:
                return Transform.from_xyz_quat(state["xyz"], state["quat"])
        raise KeyError(f"no tag {tag_id} in the ground truth")

    def lookup(self, target: str, source: str, timeout: float = 10.0) -> Transform:
        """A tf lookup that waits out a busy host's late transforms (timeout: wall seconds)."""
        deadline = time.monotonic() + timeout
        while True:
            try:
                return self.tf.lookup(target, source)
            except FrameError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.05)

    def in_base(self, world_pose: Transform) -> Transform:
        return self.robot().inverse() * world_pose

    def camera_offset(self) -> np.ndarray:
        """The head camera in base_footprint (x forward of the base centre, z its height)."""
        return self.lookup("base_footprint", HEAD_CAMERA_FRAME).translation

    def view_pose(self, target: np.ndarray, normal: np.ndarray, distance: float,
                  off_normal_deg: float = 0.0) -> tuple[float, float, float]:
        """A base pose (x, y, yaw) whose camera is `distance` from `target` horizontally, looking at it
        from `off_normal_deg` beside its (horizontal) normal."""
        out = np.array([normal[0], normal[1]]) / np.linalg.norm(normal[:2])
        angle = math.radians(off_normal_deg)
        direction = np.array([out[0] * math.cos(angle) - out[1] * math.sin(angle),
                              out[0] * math.sin(angle) + out[1] * math.cos(angle)])
        camera = np.asarray(target[:2]) + direction * distance
        yaw = math.atan2(-direction[1], -direction[0])
        forward = self.camera_offset()[0]
        return float(camera[0] - forward * math.cos(yaw)), float(camera[1] - forward * math.sin(yaw)), yaw

    def drive_to(self, x: float, y: float, yaw: float, timeout: float = 60.0, tolerance_m: float = 0.02,
                 tolerance_rad: float = 0.02) -> bool:
        """Steers base/cmd_vel by the true pose until there and at rest (timeout: sim seconds)."""
        deadline = self.clock.now() + timeout
        settled_since = None
        while self.clock.now() < deadline:
            rx, ry, ryaw = self.robot_xy_yaw()
            dx, dy = x - rx, y - ry
            ex, ey = math.cos(ryaw) * dx + math.sin(ryaw) * dy, -math.sin(ryaw) * dx + math.cos(ryaw) * dy
            eyaw = math.atan2(math.sin(yaw - ryaw), math.cos(yaw - ryaw))
            there = math.hypot(ex, ey) < tolerance_m and abs(eyaw) < tolerance_rad
            speed = min(0.8, 2.0 * math.hypot(ex, ey))
            scale = speed / math.hypot(ex, ey) if math.hypot(ex, ey) > 1e-9 else 0.0
            self._twist(*((0.0, 0.0, 0.0) if there else (ex * scale, ey * scale, float(np.clip(2.5 * eyaw, -1.5, 1.5)))))
            if there:
                settled_since = settled_since if settled_since is not None else self.clock.now()
                if self.clock.now() - settled_since > 0.3:   # the watchdog (0.2 s) has stopped it: at rest
                    return True
            else:
                settled_since = None
            self.clock.sleep(1.0 / DRIVE_HZ)
        self._twist(0.0, 0.0, 0.0)
        return False

    def _twist(self, vx: float, vy: float, wz: float) -> None:
        msg = twist_t()
        msg.header.utime = self.clock.now_utime()
        msg.linear, msg.angular = [vx, vy, 0.0], [0.0, 0.0, wz]
        self.bus.publish("base/cmd_vel", msg)

    def point_head(self, pan: float, tilt: float, timeout: float = 10.0) -> bool:
        """Commands the head joints directly (no arm service needed) and waits until they are there."""
        msg = joint_command_t()
        msg.header.utime = self.clock.now_utime()
        msg.name, msg.position = ["head_pan_joint", "head_tilt_joint"], [pan, tilt]
        msg.velocity, msg.max_effort, msg.n = [0.0, 0.0], [0.0, 0.0], 2
        self.bus.publish("joint_command", msg)

        def there() -> bool:
            with self._lock:
                joints = dict(self._joints)
            return (abs(joints.get("head_pan_joint", 99) - pan) < 0.01
                    and abs(joints.get("head_tilt_joint", 99) - tilt) < 0.01)
        if not self.clock.wait_until(there, timeout, poll=0.05):
            return False
        return self.clock.sleep(0.3)     # the servo settles; the next capture sees the new view

    def close(self) -> None:
        self.tf.close()


def true_face_xyz() -> np.ndarray:
    """Where the seated person's face photo is, in the world: the home built in-process."""
    import pybullet as p

    from sim_bridge.world import Home
    client = p.connect(p.DIRECT)
    try:
        return np.array(Home(client, "default").mechanisms["person"].face_pose.xyz)
    finally:
        p.disconnect(client)


def detect_tags(client: ActionClient, ids: list[int], timeout_s: float = 3.0):
    goal = detect_tags_goal_t()
    goal.ids, goal.n, goal.timeout_s = list(ids), len(ids), timeout_s
    return client.call(goal, timeout=timeout_s + 30.0, server_timeout=20.0)


def detect_face(client: ActionClient, frame: str, orientation: str = "", timeout_s: float = 3.0):
    goal = detect_face_goal_t()
    goal.frame_name, goal.orientation_frame, goal.timeout_s = frame, orientation, timeout_s
    return client.call(goal, timeout=timeout_s + 30.0, server_timeout=20.0)


def snapshot(client: ActionClient, frame: str = "", stride: int = 2, with_hires: bool = False):
    goal = rgbd_snapshot_goal_t()
    goal.frame, goal.stride, goal.with_hires = frame, stride, with_hires
    return client.call(goal, timeout=30.0, server_timeout=20.0)


def _stat(values: list[float], how=np.median, digits: int = 2) -> float | None:
    return round(float(how(values)), digits) if values else None


def run(n: int | None = None, quiet: bool = False) -> dict:
    views = n or DEFAULT_VIEWS
    rng = np.random.default_rng(0)
    say = (lambda *a: None) if quiet else (lambda *a: print(*a, file=sys.stderr))
    with processes.private_set([["-m", "sim_bridge", "--rtf", os.environ.get("ROSCO_RTF") or "max"],
                                ["-m", "services.robot_state"],
                                ["-m", "services.perception", "--tag-hz", "0"]]) as url:
        with Bus("bench-perception", url) as bus:
            clock = Clock(bus)
            scene = Scene(bus, clock)
            if not scene.wait_ready(60):
                raise RuntimeError("the launched set did not come up (sim clock, truth, odom on tf)")
            tags, faces, snaps = (ActionClient(bus, clock, spec, lost_timeout=5.0)   # a busy host's heartbeats
                                  for spec in (DETECT_TAGS, DETECT_FACE, RGBD_SNAPSHOT))
            errors: dict[str, list[float]] = {}
            for distance in (1.0, 2.0):
                for i in range(views):
                    view_started = time.perf_counter()
                    tag_id = list(BENCH_TAGS)[i % len(BENCH_TAGS)]
                    truth = scene.tag(tag_id)
                    off = float(rng.uniform(*BENCH_TAGS[tag_id]))
                    pose = scene.view_pose(truth.translation, truth.rotation.apply([0, 0, 1]), distance, off)
                    if not scene.drive_to(*pose):
                        errors.setdefault("unreached", []).append(1.0)
                        say(f"could not reach {pose}")
                        continue
                    started = time.perf_counter()
                    handle = detect_tags(tags, [tag_id])
                    errors.setdefault("detect_tags_ms", []).append((time.perf_counter() - started) * 1e3)
                    if handle.status is not GoalStatus.SUCCEEDED or handle.result.n_missing:
                        errors.setdefault(f"missed_{distance:g}m", []).append(1.0)
                        continue
                    seen = scene.lookup("base_footprint", tag_frame(tag_id))
                    true_in_base = scene.in_base(truth)
                    key = f"{distance:g}m"
                    errors.setdefault(f"pos_{key}", []).append(
                        float(np.linalg.norm(seen.translation - true_in_base.translation)) * 1e3)
                    errors.setdefault(f"rot_{key}", []).append(rotation_error_deg(seen, true_in_base))
                    errors.setdefault("view_wall_s", []).append(time.perf_counter() - view_started)
                    say(f"tag {tag_id} at {distance:g} m, {off:+.0f} deg: {errors[f'pos_{key}'][-1]:.1f} mm, "
                        f"{errors[f'rot_{key}'][-1]:.2f} deg ({errors['view_wall_s'][-1]:.1f} s wall)")
            face = true_face_xyz()
            for i in range(views):
                distance = float(rng.uniform(1.2, 2.0))     # nearer, the base meets the person's feet
                pose = scene.view_pose(face, np.array([1.0, 0.0, 0.0]), distance, float(rng.uniform(-20, 20)))
                if not scene.drive_to(*pose):
                    errors.setdefault("unreached", []).append(1.0)
                    continue
                handle = detect_face(faces, "bench_face")
                if handle.status is not GoalStatus.SUCCEEDED or not handle.result.found:
                    errors.setdefault("face_missed", []).append(1.0)
                    continue
                seen = scene.lookup("base_footprint", "bench_face").translation
                true_in_base = scene.robot().inverse().apply(face)
                errors.setdefault("face_cm", []).append(float(np.linalg.norm(seen - true_in_base)) * 100)
            for _ in range(max(3, views)):
                started = time.perf_counter()
                handle = snapshot(snaps, "base_footprint")
                _, xyz, _ = decode_cloud(bytes(handle.result.cloud))
                errors.setdefault("snapshot_ms", []).append((time.perf_counter() - started) * 1e3)
                errors.setdefault("cloud_bytes", []).append(float(handle.result.cloud_size))
                errors.setdefault("cloud_points", []).append(float(len(xyz)))
            for client in (tags, faces, snaps):
                client.close()
            scene.close()
    result: dict = {"benchmark": "perception", "views_per_distance": views, "tag_size_m": 0.10,
                    "camera_errors": float(os.environ.get("ROSCO_CAMERA_ERRORS") or 1.0)}
    for key in ("1m", "2m"):
        result[f"tag_pos_err_mm_p50_{key}"] = _stat(errors.get(f"pos_{key}", []))
        result[f"tag_pos_err_mm_max_{key}"] = _stat(errors.get(f"pos_{key}", []), np.max)
        result[f"tag_rot_err_deg_p50_{key}"] = _stat(errors.get(f"rot_{key}", []))
        result[f"tag_rot_err_deg_max_{key}"] = _stat(errors.get(f"rot_{key}", []), np.max)
        result[f"tag_missed_{key}"] = len(errors.get(f"missed_{key}", []))
    result.update({
        "detect_tags_ms_p50": _stat(errors.get("detect_tags_ms", []), digits=1),
        "tag_view_wall_s_p50": _stat(errors.get("view_wall_s", []), digits=1),
        "face_pos_err_cm_p50": _stat(errors.get("face_cm", [])),
        "face_pos_err_cm_max": _stat(errors.get("face_cm", []), np.max),
        "face_missed": len(errors.get("face_missed", [])),
        "views_unreached": len(errors.get("unreached", [])),
        "snapshot_ms": _stat(errors.get("snapshot_ms", []), digits=1),
        "snapshot_cloud_points": int(_stat(errors.get("cloud_points", []), digits=0) or 0),
        "snapshot_cloud_bytes": int(_stat(errors.get("cloud_bytes", []), digits=0) or 0),
    })
    limits = {"tag_pos_err_mm_p50_1m": 10, "tag_rot_err_deg_p50_1m": 2, "tag_pos_err_mm_p50_2m": 20,
              "tag_rot_err_deg_p50_2m": 3, "face_pos_err_cm_p50": 5}
    result["targets_met"] = all(result[k] is not None and result[k] < limit for k, limit in limits.items())
    return result
