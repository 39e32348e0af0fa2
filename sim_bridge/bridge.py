"""The sim bridge process: the PR2's "hardware" in a simulated home, over LCM only.

One physics thread owns PyBullet; it ticks at PHYSICS_HZ (physics, and PyBullet's joint
motors: the servo loops). LCM handlers never touch it: they queue commands and
requests, which the physics thread applies between steps. So a real-robot bridge could
replace this process without any other process noticing. Time is the simulator's own: it
publishes the sim clock every physics step and paces itself to `rtf` x real time (or as fast
as it can with `rtf=None`).
"""
from __future__ import annotations

import collections
import json
import logging
import math
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
import pybullet as p

from lcmtypes import (
    accelerometer_t,
    compressed_image_t,
    gripper_command_t,
    gripper_state_t,
    ground_truth_t,
    header_t,
    joint_command_t,
    joint_state_t,
    laser_scan_t,
    mechanism_state_t,
    odometry_t,
    reset_robot_goal_t,
    reset_robot_result_t,
    run_stop_t,
    sim_clock_t,
    snapshot_goal_t,
    snapshot_result_t,
    tactile_t,
    twist_t,
)
from pr2_description import (
    ACCELEROMETER_FRAMES,
    ARM_JOINTS,
    BASE_LASER_FRAME,
    FINGER_JOINTS,
    FINGERTIP_LINKS,
    HEAD_CAMERA_FRAME,
    HEAD_JOINTS,
    TOOL_FRAMES,
    TORSO_JOINT,
    TUCK_PRESETS,
    fingertip_cells,
    joint_limits,
)
from rosco.actions import ActionServer, ServerGoalHandle
from rosco.bus import Bus, RateLimitedWarning
from rosco.channels import (
    ACCEL_BATCH,
    ACCEL_HZ,
    CLOCK_HZ,
    GRIPPER_STATE_HZ,
    GROUND_TRUTH_HZ,
    JOINT_STATES_HZ,
    LASER_HZ,
    ODOM_HZ,
    PHYSICS_HZ,
    RESET_ROBOT,
    SNAPSHOT,
    TACTILE_HZ,
)
from rosco.clock import SIM_CLOCK_CHANNEL, Clock
from rosco.errors import UserError
from rosco.images import encode_depth, encode_rgb
from sim_bridge import camera, robot
from sim_bridge.base import HolonomicBase, Pose2D
from sim_bridge.grippers import Gripper, GripperLinks
from sim_bridge.laser import BEAMS, RANGE_MAX_M, RANGE_MIN_M, ROBOT_COLLISION_GROUP, BaseLaser
from sim_bridge.servos import JointServos, ServoJoint
from sim_bridge.world import Home

log = logging.getLogger("rosco.sim_bridge")
SIDES = ("left", "right")
# The PR2's arms are spring-counterbalanced. The weight of the links that load a horizontal
# joint axis is cancelled (links under 0.5 kg are left to the motors; the pan links turn
# about vertical axes and need no help).
COUNTERBALANCED_LINKS = tuple(f"{s}_{link}" for s in "lr" for link in (
    "shoulder_lift_link", "upper_arm_link", "elbow_flex_link", "forearm_link", "wrist_flex_link",
    "gripper_palm_link")) + ("head_tilt_link",)
FINGERTIP_FRICTION = 1.5
START_CLEARANCE_M = 0.05
RANDOM_START_TRIES = 200


@dataclass
class Request:
    """Work for the physics thread from another thread, with its answer."""

    run: Callable[[], Any]
    done: threading.Event = field(default_factory=threading.Event)
    result: Any = None
    error: Exception | None = None


class Schedule:
    """Fires at a fixed rate in sim time."""

    def __init__(self, hz: float) -> None:
        self.period = 1.0 / hz if hz > 0 else math.inf
        self.next = 0.0 if hz > 0 else math.inf

    def due(self, now: float) -> bool:
        if now + 1e-9 < self.next:
            return False
        self.next = max(self.next + self.period, now)
        return True


class SimBridge:
    """The PR2 in its home, stepped at PHYSICS_HZ, talking over `bus`."""

    def __init__(self, bus: Bus | None, home: str = "default", seed: int = 0, gui: bool = False,
                 stream_hz: float = 0.0, start_room: str | None = None, start_pose: str | None = None,
                 lighting_variation: float = 1.0, start_holding: str | None = None,
                 camera_errors: float = 1.0) -> None:
        self.bus = bus
        self.dt = 1.0 / PHYSICS_HZ
        self.rng = np.random.default_rng(seed)
        self.client = p.connect(p.GUI if gui else p.DIRECT)
        p.setGravity(0, 0, -9.81, physicsClientId=self.client)
        p.setTimeStep(self.dt, physicsClientId=self.client)
        self.home = Home(self.client, home, seed)
        # Each run's light differs a little (direction, brightness, colour), drawn from its seed.
        self.lighting = camera.LightingVariation.draw(seed, lighting_variation)
        # And its head camera is off its calibration a little, with noisy images (docs/sim_bridge.md).
        self.camera_errors = camera.CameraErrors.draw(seed, camera_errors)
        start = self.start_pose = self._start(start_pose)
        self.pr2 = robot.load_pr2(self.client, (start.x, start.y, 0.0), start.yaw)
        self._configure_robot()
        self._point_head(start_pose)
        self.base = HolonomicBase(self.client, self.pr2.body_id, start, self.rng)
        if start_room:
            self.base.teleport(self.random_start(start_room, seed))
        self.start_holding = self._start_holding(start_holding)
        self.sim_time = 0.0
        self.run_stopped = False
        self.steps = 0
        # Wall seconds spent in physics and in sensors out, for `rosco bench sim`.
        self.wall_s = {"physics": 0.0, "sensors": 0.0}
        self._inbox: collections.deque[Callable[[], None]] = collections.deque()
        self._requests: collections.deque[Request] = collections.deque()
        self._seq = 0
        self._schedules = {name: Schedule(hz) for name, hz in (
            ("clock", CLOCK_HZ), ("joint_states", JOINT_STATES_HZ), ("odom", ODOM_HZ), ("scan", LASER_HZ),
            ("tactile", TACTILE_HZ), ("accel", ACCEL_HZ / ACCEL_BATCH), ("gripper_state", GRIPPER_STATE_HZ),
            ("ground_truth", GROUND_TRUTH_HZ), ("stream", stream_hz))}
        self._sensing = Schedule(ACCEL_HZ)
        # The accelerometer samples since the last message, per side (bounded: no bus, no reader).
        self._accel_samples = {side: collections.deque(maxlen=ACCEL_BATCH) for side in self.grippers}
        self._servers: list[ActionServer] = []
        self.clock: Clock | None = None
        self._warn = RateLimitedWarning(log)
        if bus is not None:
            self._connect(bus)

    # -- set-up ---------------------------------------------------------------
    def _configure_robot(self) -> None:
        c, body = self.client, self.pr2.body_id
        for link in [-1, *self.pr2.link_index.values()]:
            p.setCollisionFilterGroupMask(body, link, ROBOT_COLLISION_GROUP, 0xFFFF, physicsClientId=c)
        limits = joint_limits()
        names = [n for side in SIDES for n in ARM_JOINTS[side]] + [TORSO_JOINT, *HEAD_JOINTS]
        servo_joints = [ServoJoint(n, self.pr2.joint_index[n], limits[n].lower, limits[n].upper,
                                   limits[n].velocity, limits[n].effort, limits[n].continuous) for n in names]
        for side in SIDES:
            for name, value in TUCK_PRESETS[f"{side[0]}_arm_tucked"].items():
                p.resetJointState(body, self.pr2.joint_index[name], value, physicsClientId=c)
        counterbalanced = [self.pr2.link_index[name] for name in COUNTERBALANCED_LINKS]
        self.servos = JointServos(c, body, servo_joints, counterbalanced)
        self.grippers: dict[str, Gripper] = {}
        for side in SIDES:
            tips = tuple(self.pr2.link_index[n] for n in FINGERTIP_LINKS[side])
            for tip in tips:
                p.changeDynamics(body, tip, lateralFriction=FINGERTIP_FRICTION, physicsClientId=c)
            links = GripperLinks(side, tuple(self.pr2.joint_index[n] for n in FINGER_JOINTS[side]),
                                 tips, self.pr2.link_index[ACCELEROMETER_FRAMES[side]])
            cells = tuple(fingertip_cells(n)[0] for n in FINGERTIP_LINKS[side])
            self.grippers[side] = Gripper(c, body, links, cells, self.rng)
        self.laser = BaseLaser(c, body, self.pr2.link_index[BASE_LASER_FRAME], self.rng)
        self._state_joints = [n for n in self.pr2.movable_joints]
        self._state_indices = [self.pr2.joint_index[n] for n in self._state_joints]

    def _start(self, given: str | None) -> Pose2D:
        """The home's default start, one of its named poses, or "x,y,yaw_deg"."""
        return Pose2D(*self.home.site.start_pose(given, f"--start-pose {given!r}"))

    def _point_head(self, start_pose: str | None, otherwise_deg: list[float] | None = None) -> None:
        """A named start pose may give head_deg [pan, tilt]: the head turned to see its tag; else
        `otherwise_deg` if given (a placed robot's head is put as a start there would have it)."""
        named = self.home.site.robot_start.poses.get(start_pose or "")
        head_deg = named.head_deg if named is not None and named.head_deg is not None else otherwise_deg
        if head_deg is None:
            return
        angles = [math.radians(v) for v in head_deg]
        for joint, value in zip(HEAD_JOINTS, angles, strict=True):
            p.resetJointState(self.pr2.body_id, self.pr2.joint_index[joint], value, physicsClientId=self.client)
        self.servos.command(list(HEAD_JOINTS), angles, [0.0, 0.0], [0.0, 0.0])

    def _start_holding(self, spec: str | None) -> dict[str, str]:
        """"side:object" (e.g. right:pill_box): that arm starts untucked with the home's graspable
        object handed to its gripper, which closes on it a few seconds in. Returns {side: object}."""
        if not spec:
            return {}
        side, _, name = spec.partition(":")
        objects = {n: body for body, n in self.home.graspable.items()}
        if side not in SIDES or not name:
            raise UserError(f"--start-holding {spec!r}: give side:object, side 'left' or 'right' "
                            f"(e.g. right:pill_box)")
        if name not in objects:
            raise UserError(f"--start-holding {spec!r}: home '{self.home.name}' has no graspable object "
                            f"'{name}'; it has: {', '.join(sorted(objects)) or 'none'}")
        c, body = self.client, self.pr2.body_id
        carry = TUCK_PRESETS[f"{side[0]}_arm_untucked"]
        for joint, value in carry.items():
            p.resetJointState(body, self.pr2.joint_index[joint], value, physicsClientId=c)
        self.servos.command(list(carry), list(carry.values()), [0.0] * len(carry), [0.0] * len(carry))
        self.grippers[side].hand_over(objects[name], self.pr2.link_index[TOOL_FRAMES[side]], 0.0)
        return {side: name}

    def random_start(self, room: str, seed: int) -> Pose2D:
        """A collision-free pose in the room's start region, facing anywhere (experiments only)."""
        regions = self.home.site.robot_start.regions
        if room not in regions:
            raise UserError(f"home '{self.home.name}' has no start region '{room}'; "
                            f"known: {', '.join(sorted(regions))}")
        x0, y0, x1, y1 = regions[room]
        rng = np.random.default_rng(seed)
        others = [b for b in range(p.getNumBodies(physicsClientId=self.client))
                  if p.getBodyUniqueId(b, physicsClientId=self.client) not in (self.pr2.body_id, self.home.floor)]
        for _ in range(RANDOM_START_TRIES):
            pose = Pose2D(rng.uniform(x0, x1), rng.uniform(y0, y1), rng.uniform(-math.pi, math.pi))
            self.base.teleport(pose)
            p.performCollisionDetection(physicsClientId=self.client)
            if not any(p.getClosestPoints(self.pr2.body_id, other, START_CLEARANCE_M, physicsClientId=self.client)
                       for other in others):
                return pose
        raise UserError(f"no collision-free start pose found in '{room}' after {RANDOM_START_TRIES} tries")

    # -- LCM ------------------------------------------------------------------
    def _connect(self, bus: Bus) -> None:
        # Handlers run on the LCM thread: they check a command and queue it for the physics thread.
        bus.subscribe("joint_command", joint_command_t, self._queue_checked(_joint_command_problem,
                                                                             self._on_joint_command))
        bus.subscribe("base/cmd_vel", twist_t, self._queue_checked(_twist_problem, lambda m: self.base.command(
            m.linear[0], m.linear[1], m.angular[2], self.sim_time)))
        bus.subscribe("gripper/command", gripper_command_t, self._queue_checked(_gripper_problem,
                                                                                self._on_gripper_command))
        bus.subscribe("run_stop", run_stop_t, lambda m: self._inbox.append(lambda: self.set_run_stop(m.engaged)))
        clock = self.clock = Clock.driven()  # its actions are stamped in its own sim time
        self._servers = [
            ActionServer(bus, clock, SNAPSHOT, self._execute_snapshot, validate=_validate_snapshot,
                         policy="queue").start(),
            ActionServer(bus, clock, RESET_ROBOT, self._execute_reset, validate=self._reset_problem,
                         policy="queue").start(),
        ]

    def _queue_checked(self, problem: Callable[[Any], str | None],
                       apply: Callable[[Any], None]) -> Callable[[Any], None]:
        def handler(msg: Any) -> None:
            why = problem(msg)
            if why:
                self._warn.warn(why.split(":")[0], f"ignored a command: {why}")
            else:
                self._inbox.append(lambda: apply(msg))
        return handler

    def close(self) -> None:
        for server in self._servers:
            server.close()
        if p.isConnected(self.client):
            p.disconnect(self.client)

    def _on_joint_command(self, msg: joint_command_t) -> None:
        if self.run_stopped:
            return
        unknown = self.servos.command(list(msg.name), list(msg.position), list(msg.velocity),
                                      list(msg.max_effort), age=self.sim_time - msg.header.utime / 1e6)
        if unknown:
            log.warning("joint_command names joints the bridge does not servo: %s", ", ".join(unknown))

    def _on_gripper_command(self, msg: gripper_command_t) -> None:
        if self.run_stopped:
            return
        if msg.side not in self.grippers:
            log.warning("gripper/command for unknown side %r (use 'left' or 'right')", msg.side)
            return
        self.grippers[msg.side].command(msg.gap, msg.max_effort)

    def set_run_stop(self, engaged: bool) -> None:
        """Engaged: every joint holds and the base stops, from this physics tick on."""
        if engaged and not self.run_stopped:
            self.servos.hold()
            for gripper in self.grippers.values():
                gripper.hold()
        self.run_stopped = engaged

    def call_in_physics_thread(self, run: Callable[[], Any], timeout: float = 30.0) -> Any:
        request = Request(run)
        self._requests.append(request)
        if not request.done.wait(timeout):
            raise TimeoutError("the physics thread did not answer")
        if request.error is not None:
            raise request.error
        return request.result

    def _execute_snapshot(self, handle: ServerGoalHandle) -> snapshot_result_t:
        goal: snapshot_goal_t = handle.goal
        return self.call_in_physics_thread(lambda: self.snapshot(goal.camera, goal.with_depth))

    def _reset_problem(self, goal: reset_robot_goal_t) -> str | None:
        """A start_pose that names no pose of the home and is no "x,y,yaw_deg" is refused."""
        try:
            if goal.start_pose:
                self.home.site.start_pose(goal.start_pose, f"start_pose {goal.start_pose!r}")
        except UserError as err:
            return str(err)
        return None

    def _execute_reset(self, handle: ServerGoalHandle) -> reset_robot_result_t:
        goal: reset_robot_goal_t = handle.goal

        def reset() -> reset_robot_result_t:
            if goal.start_pose:      # carried there: odometry runs on, the head as at a start there
                pose = Pose2D(*self.home.site.start_pose(goal.start_pose, "start_pose"))
                self.base.teleport(pose, restart_odometry=False)
                self._point_head(goal.start_pose, otherwise_deg=[0.0, 0.0])
            elif goal.random:
                pose = self.random_start(goal.room, goal.seed)
            else:
                pose = self.start_pose
                self.base.teleport(pose)
            result = reset_robot_result_t()
            result.pose.position = [pose.x, pose.y, 0.0]
            result.pose.orientation = list(pose.quat())
            return result

        try:
            return self.call_in_physics_thread(reset)
        except UserError as err:
            handle.abort(text=str(err))
            return None

    # -- the loop -------------------------------------------------------------
    def step(self) -> None:
        """One physics tick: commands in, servo loops, physics, mechanisms, sensors out."""
        while self._inbox:
            self._inbox.popleft()()
        halted = self.run_stopped
        self.servos.step(halted, self.dt)
        for gripper in self.grippers.values():
            gripper.update_hand_over(self.sim_time)
            gripper.step()
        self.base.step(self.dt, self.sim_time, halted)
        started = time.perf_counter()
        p.stepSimulation(physicsClientId=self.client)
        stepped = time.perf_counter()
        self.wall_s["physics"] += stepped - started
        self.home.update(self.dt)
        self.sim_time += self.dt
        self.steps += 1
        if self._sensing.due(self.sim_time):
            for side, gripper in self.grippers.items():
                gripper.sense(self._sensing.period)
                self._accel_samples[side].append(gripper.measured_acceleration().tolist())
        if self.bus is not None:
            started = time.perf_counter()
            self._publish()
            self.wall_s["sensors"] += time.perf_counter() - started
        while self._requests:
            request = self._requests.popleft()
            try:
                request.result = request.run()
            except Exception as exc:  # handed back to the requesting thread
                request.error = exc
            request.done.set()

    def run(self, stop: threading.Event, rtf: float | None = 1.0, duration_s: float | None = None) -> None:
        """Steps until `stop` (or `duration_s` of sim time), paced to rtf x real time."""
        wall_start, sim_start = time.perf_counter(), self.sim_time
        while not stop.is_set():
            if duration_s is not None and self.sim_time - sim_start >= duration_s:
                return
            self.step()
            if rtf:
                ahead = (self.sim_time - sim_start) / rtf - (time.perf_counter() - wall_start)
                if ahead > 0:
                    time.sleep(ahead)

    # -- sensors out ----------------------------------------------------------
    def _header(self, frame: str = "") -> header_t:
        self._seq += 1
        header = header_t()
        header.utime, header.seq, header.frame_id = self.utime, self._seq, frame
        return header

    @property
    def utime(self) -> int:
        return int(round(self.sim_time * 1e6))

    def _publish(self) -> None:
        bus, now = self.bus, self.sim_time
        due = {name: s.due(now) for name, s in self._schedules.items()}
        if due["clock"]:
            if self.clock is not None:
                self.clock.advance(self.utime)
            clock = sim_clock_t()
            clock.utime, clock.real_time_factor = self.utime, 0.0
            bus.publish(SIM_CLOCK_CHANNEL, clock)
        if due["joint_states"]:
            bus.publish("joint_states", self.joint_states())
        if due["odom"]:
            bus.publish("base/odom", self.odometry())
        if due["scan"]:
            bus.publish("base/scan", self.laser_scan())
        for side, gripper in self.grippers.items():
            if due["tactile"]:
                bus.publish(f"gripper/{side}/tactile", self.tactile(side))
            if due["accel"] and self._accel_samples[side]:
                msg = accelerometer_t()
                msg.header = self._header(ACCELEROMETER_FRAMES[side])
                msg.side, msg.sample_period_s = side, self._sensing.period
                msg.samples = list(self._accel_samples[side])
                msg.n = len(msg.samples)
                self._accel_samples[side].clear()
                bus.publish(f"gripper/{side}/accel", msg)
            if due["gripper_state"]:
                msg = gripper_state_t()
                msg.header, msg.side = self._header(), side
                msg.gap, msg.effort, msg.stalled = gripper.gap(), gripper.applied_effort(), gripper.stalled
                bus.publish(f"gripper/{side}/state", msg)
        if due["ground_truth"]:
            bus.publish("sim/ground_truth", self.ground_truth())
        if due["stream"]:
            shot = self.snapshot("head_rgbd", with_depth=True)
            bus.publish("camera/head_rgb", shot.rgb)
            bus.publish("camera/head_depth", shot.depth)

    def joint_states(self) -> joint_state_t:
        states = p.getJointStates(self.pr2.body_id, self._state_indices, physicsClientId=self.client)
        msg = joint_state_t()
        msg.header = self._header()
        msg.name = list(self._state_joints) + [f"{s[0]}_gripper_joint" for s in SIDES]
        msg.position = [s[0] for s in states] + [self.grippers[s].gap() for s in SIDES]
        msg.velocity = [s[1] for s in states] + [0.0, 0.0]
        msg.effort = [s[3] for s in states] + [self.grippers[s].applied_effort() for s in SIDES]
        msg.n = len(msg.name)
        return msg

    def odometry(self) -> odometry_t:
        pose = self.base.update_odometry()
        msg = odometry_t()
        msg.header, msg.child_frame_id = self._header("odom"), "base_footprint"
        msg.pose.position = [pose.x, pose.y, 0.0]
        msg.pose.orientation = list(pose.quat())
        vx, vy, wz = self.base.odom_velocity
        msg.linear_velocity, msg.angular_velocity = [vx, vy, 0.0], [0.0, 0.0, wz]
        return msg

    def laser_scan(self) -> laser_scan_t:
        msg = laser_scan_t()
        msg.header = self._header(BASE_LASER_FRAME)
        msg.angle_min, msg.angle_max = float(self.laser.angles[0]), float(self.laser.angles[-1])
        msg.angle_increment, msg.time_increment = self.laser.increment, 0.0
        msg.scan_time, msg.range_min, msg.range_max = 1.0 / LASER_HZ, RANGE_MIN_M, RANGE_MAX_M
        msg.ranges = self.laser.scan().tolist()
        msg.n = BEAMS
        return msg

    def tactile(self, side: str) -> tactile_t:
        left, right = self.grippers[side].pressures()
        msg = tactile_t()
        msg.header, msg.side = self._header(), side
        msg.left_finger, msg.right_finger = left.tolist(), right.tolist()
        return msg

    def ground_truth(self) -> ground_truth_t:
        """EVALUATION ONLY."""
        truth = self.home.ground_truth()
        lights = truth.pop("lights")
        msg = ground_truth_t()
        msg.header = self._header("world")
        pose = self.base.true_pose()
        msg.robot_pose.position, msg.robot_pose.orientation = [pose.x, pose.y, 0.0], list(pose.quat())
        for name, state in truth.items():
            entry = mechanism_state_t()
            entry.name, entry.state_json = name, json.dumps(state, default=_jsonable)
            msg.mechanisms.append(entry)
        msg.n = len(msg.mechanisms)
        msg.lights_json = json.dumps(lights)
        msg.held_json = json.dumps({side: g.held_body(self.home.graspable) for side, g in self.grippers.items()})
        return msg

    def snapshot(self, camera_name: str, with_depth: bool) -> snapshot_result_t:
        """Renders the head camera; the camera pose is given in base_footprint, as tf would."""
        model = camera.HEAD_RGBD if camera_name == "head_rgbd" else camera.HEAD_HIRES
        optical = self.pr2.link_index[HEAD_CAMERA_FRAME]
        state = p.getLinkState(self.pr2.body_id, optical, computeForwardKinematics=1, physicsClientId=self.client)
        xyz, quat = state[4], state[5]       # where the URDF (and so tf) says the camera is
        true_xyz, true_quat = self.camera_errors.true_pose(xyz, quat)
        rendered = camera.render(self.client, self.camera_errors.true_model(model), true_xyz, true_quat,
                                 camera.lighting_at(self.home, true_xyz, self.lighting), with_depth)
        rendered = self.camera_errors.add_noise(rendered, self.rng)
        base_xyz, base_quat = p.getBasePositionAndOrientation(self.pr2.body_id, physicsClientId=self.client)
        inv_xyz, inv_quat = p.invertTransform(base_xyz, base_quat)
        rel_xyz, rel_quat = p.multiplyTransforms(inv_xyz, inv_quat, xyz, quat)
        result = snapshot_result_t()
        result.rgb = self._image(model, "jpeg", encode_rgb(rendered.rgb), rel_xyz, rel_quat)
        result.has_depth = with_depth and rendered.depth_m is not None
        if result.has_depth:
            result.depth = self._image(model, "png16_mm", encode_depth(rendered.depth_m), rel_xyz, rel_quat)
        return result

    def _image(self, model: Any, fmt: str, data: bytes, xyz: tuple, quat: tuple) -> compressed_image_t:
        msg = compressed_image_t()
        msg.header = self._header("base_footprint")
        msg.camera, msg.format, msg.info = model.name, fmt, camera.camera_info(model)
        msg.camera_pose.position, msg.camera_pose.orientation = list(xyz), list(quat)
        msg.data, msg.size = data, len(data)
        return msg


def _finite(values: Any) -> bool:
    return all(math.isfinite(v) for v in values)


def _joint_command_problem(msg: joint_command_t) -> str | None:
    if not (len(msg.name) == len(msg.position) == len(msg.velocity) == len(msg.max_effort) == msg.n):
        return "joint_command: name, position, velocity and max_effort must all have n entries"
    if not (_finite(msg.position) and _finite(msg.velocity) and _finite(msg.max_effort)):
        return "joint_command: a position, velocity or effort is not a finite number"
    return None


def _twist_problem(msg: twist_t) -> str | None:
    if not (_finite(msg.linear) and _finite(msg.angular)):
        return "base/cmd_vel: a velocity is not a finite number"
    return None


def _gripper_problem(msg: gripper_command_t) -> str | None:
    if not (math.isfinite(msg.gap) and math.isfinite(msg.max_effort)):
        return "gripper/command: gap or max_effort is not a finite number"
    return None


def _validate_snapshot(goal: snapshot_goal_t) -> str | None:
    if goal.camera not in ("head_rgbd", "head_hires"):
        return f"unknown camera {goal.camera!r}; use 'head_rgbd' or 'head_hires'"
    if goal.camera == "head_hires" and goal.with_depth:
        return "head_hires has no depth of its own: ask head_rgbd for the registered depth"
    return None


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    raise TypeError(f"not JSON-serialisable: {type(value).__name__}")

