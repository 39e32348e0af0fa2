"""The base service: localization on the map, and the navigate / navigate_refined actions.

Threads: the bus's handler thread files odometry, scans and joint states; one worker aligns
each new scan to the map (and marks unmapped obstacles while a goal drives); the main loop
publishes map -> odom on tf at TF_HZ; each action goal runs on its server's worker. One goal
at a time drives the base: a newer goal of either action replaces the running one.
"""
from __future__ import annotations

import contextlib
import math
import threading
import time
from typing import Callable, Iterator

import numpy as np

from homes.occupancy import OccupancyMap
from lcmtypes import (
    base_pose_t,
    goal_id_t,
    laser_scan_t,
    navigate_feedback_t,
    navigate_goal_t,
    navigate_result_t,
    odometry_t,
    pose_t,
    tf_t,
    twist_t,
)
from rosco.actions import ActionServer, ServerGoalHandle
from rosco.bus import Bus, RateLimitedWarning
from rosco.channels import NAVIGATE, NAVIGATE_REFINED
from rosco.clock import Clock
from rosco.frames import (TF_CHANNEL, ChangedEdges, FrameError, Transform, TransformBuffer, publish_transforms,
                          transform_msg)
from rosco.process import ProcessContext
from services.base import INITIAL_POSE_CHANNEL, POSE_CHANNEL, geometry
from services.base.localization import Estimate, Localizer, OdometryHistory, scan_points
from services.base.motion import (
    COLLISION_HORIZON_S,
    Limits,
    PathFollower,
    RateLimiter,
    predicted_collision,
    safe_twist,
    settle_twist,
)
from services.base.obstacles import ObstacleLayer
from services.base.planner import CIRCUMSCRIBED_RADIUS_M, FOOTPRINT_PADDING_M, Costmap, Plan
from services.robot_io import RunStop, arm_state, fresh_joint_positions

TF_HZ = 20.0
LINKS_HZ = 5.0
BULK_TF_BYTES = 2000            # a tf message this big is robot_state's link edges
CONTROL_HZ = 20.0
REFINED_CONTROL_HZ = 50.0
# Goal tolerances (the thesis' navigation ends within a few cm). The controller settles much
# tighter on its own estimate, so the true error stays inside these.
XY_TOLERANCE_M = 0.05
YAW_TOLERANCE_RAD = math.radians(3.0)
SETTLE_XY_M = 0.015
SETTLE_YAW_RAD = math.radians(1.0)
SETTLE_TIMEOUT_S = 3.0          # inside the tolerance this long without settling: good enough
CONFIRM_WAIT_S = 0.5            # for a scan after the stop, to check the goal by the laser
PROGRESS_TIMEOUT_S = 10.0       # move_base-like patience: this long without getting closer...
PROGRESS_M = 0.05               # ...by this much is no progress
PATH_CHECK_PERIOD_S = 1.0       # how often the path ahead is checked against new obstacles
PATH_CHECK_SKIP_M = 0.3         # the stretch the base is on already (the laser check guards it)
PATH_CHECK_AHEAD_M = 2.5
RECOVERIES = ("replan", "rotate", "clear")
ROTATE_RPS = 0.8
FEEDBACK_HZ = 5.0
STOPPED_MPS = 0.005
STOP_WAIT_S = 1.0
INITIAL_SIGMA_XY_M, INITIAL_SIGMA_YAW = 0.1, 0.1
# navigate_refined: small, slow, exact, and blind.
REFINED_MAX_M = 1.0
REFINED_LIMITS = Limits(speed=0.15, turn=0.5, accel=0.5, turn_accel=1.0)
REFINED_XY_M = 0.01
REFINED_YAW_RAD = math.radians(1.0)
REFINED_SETTLE_XY_M = 0.002
REFINED_SETTLE_YAW_RAD = math.radians(0.2)
ODOM_FRESH_S = 0.1
ODOM_LOST_S = 2.0
FRAME_WAIT_S = 1.0              # clock s a goal waits for a frame gone stale (a lagging publisher)
FIRST_FIX_WAIT_S = 10.0         # a goal sent as the set comes up waits this long for the first scan match
JOINTS_WAIT_S = 1.0             # wall time for one joint-states message as a goal starts
SIDES = ("left", "right")


class GoalFrames(TransformBuffer):
    """The frame tree for resolving goals, with robot_state's moving links sampled at LINKS_HZ.

    The buffer decodes each tf message and turns each edge into a scipy Rotation: about a
    millisecond for robot_state's ~90 link edges, which at 50 Hz of sim time would keep this
    process's bus thread (odometry, scans, cancels) busy. A goal is resolved once, at its start:
    links 0.2 s old do. So a big message is skipped, undecoded, when one of exactly its size was
    taken less than 1 / LINKS_HZ ago: robot_state's link messages repeat one size; anything else
    (its once-a-second fixed edges, named frames) gets through.
    """

    def __init__(self, bus: Bus, clock: Clock) -> None:
        super().__init__(bus, clock)
        bus.unsubscribe(self._sub)
        self._sub = bus.subscribe_raw(TF_CHANNEL, self._on_raw)
        self._taken_at: dict[int, float] = {}
        self._warn = RateLimitedWarning(bus.log)

    def _on_raw(self, _channel: str, data: bytes) -> None:
        if len(data) >= BULK_TF_BYTES:
            now = self.clock.now()
            taken = self._taken_at.get(len(data), -math.inf)
            if taken <= now < taken + 1.0 / LINKS_HZ:
                return
            self._taken_at[len(data)] = now
        try:
            msg = tf_t.decode(data)
        except Exception as exc:  # any decoder failure is bad input
            self._warn.warn("tf", f"dropped a message on channel '{TF_CHANNEL}': not a valid tf_t ({exc})")
            return
        self._on_tf(msg)


class Interrupt:
    """Wakes a goal's sleeps on whatever must stop it (cancel, a newer goal, the run-stop).

    The clock's sleeps only ask `is_set()`, so one object can stand for several conditions.
    """

    def __init__(self, *conditions: Callable[[], bool]) -> None:
        self._conditions = conditions

    def is_set(self) -> bool:
        return any(condition() for condition in self._conditions)


class Stop(Exception):
    """A goal must end now; `outcome` is "preempted" or "aborted", `text` says why."""

    def __init__(self, outcome: str, text: str) -> None:
        super().__init__(text)
        self.outcome, self.text = outcome, text


def pose_msg(pose: np.ndarray) -> pose_t:
    t = geometry.to_transform(pose)
    msg = pose_t()
    msg.position, msg.orientation = [float(v) for v in t.translation], [float(v) for v in t.quat]
    return msg


def _finite(values: object) -> bool:
    return all(math.isfinite(v) for v in values)


def validate_goal(goal: navigate_goal_t) -> str | None:
    if not goal.frame:
        return "the goal has no frame: give one, e.g. 'map' or 'base_footprint' (relative to the robot)"
    if not (_finite(goal.pose.position) and _finite(goal.pose.orientation)):
        return "the goal pose has a number that is not finite"
    if math.sqrt(sum(v * v for v in goal.pose.orientation)) < 1e-6:
        return "the goal orientation is not a rotation (its quaternion is zero); identity is (0, 0, 0, 1)"
    return None


class BaseService:
    """Localization, planning and base motion for one robot on one map."""

    def __init__(self, ctx: ProcessContext, grid: OccupancyMap, start_pose: np.ndarray) -> None:
        self.ctx, self.grid = ctx, grid
        bus, clock = ctx.bus, ctx.clock
        self.log = ctx.log
        self._warn = RateLimitedWarning(ctx.log)
        self.odometry = OdometryHistory()
        self.localizer = Localizer(grid, self.odometry)
        self.localizer.set_map_to_odom(start_pose, INITIAL_SIGMA_XY_M, INITIAL_SIGMA_YAW)
        self.obstacles = ObstacleLayer(grid)
        self.static_costmap = Costmap(grid)
        self.run_stop = RunStop(bus, on_engage=self._halt)
        self.frames = GoalFrames(bus, clock)
        # The arms matter only as a goal starts (tucked?): joint states at 100 Hz are heard then.
        self.read_joints = lambda: fresh_joint_positions(bus, clock, JOINTS_WAIT_S)
        self._scan: laser_scan_t | None = None
        self._scan_ready = threading.Condition()
        self._points: tuple[float, np.ndarray] | None = None   # newest returns (base frame) and stamp
        self._laser_in_base: dict[str, np.ndarray] = {}
        self._marking = threading.Event()     # a navigate goal is driving: keep the obstacle layer
        self._drive_lock = threading.Lock()
        self._owner: threading.Event | None = None
        self._owner_lock = threading.Lock()
        self._last_twist = np.zeros(3)
        bus.subscribe("base/odom", odometry_t, self._on_odom)
        bus.subscribe("base/scan", laser_scan_t, self._on_scan)
        bus.subscribe(INITIAL_POSE_CHANNEL, base_pose_t, self._on_initial_pose)
        self._driving_goal: ServerGoalHandle | None = None
        self._driving_action = ""
        self._halted_goal: ServerGoalHandle | None = None     # cancelled: no more motion for it
        for spec in (NAVIGATE, NAVIGATE_REFINED):
            bus.subscribe(spec.channel("cancel"), goal_id_t,
                          lambda msg, action=spec.name: self._on_cancel(action, msg))
        self.servers = [
            ActionServer(bus, clock, NAVIGATE, self._navigate, validate=validate_goal, policy="preempt"),
            ActionServer(bus, clock, NAVIGATE_REFINED, self._navigate_refined, validate=validate_goal,
                         policy="preempt"),
        ]

    # -- life cycle -----------------------------------------------------------
    def run(self) -> None:
        self.ctx.bus.start()
        for server in self.servers:
            server.start()
        worker = threading.Thread(target=self._localize_loop, name="localization", daemon=True)
        worker.start()
        rate = self.ctx.clock.rate(TF_HZ)
        self.log.info("base service up: map %d x %d cells of %g m", self.grid.shape[1], self.grid.shape[0],
                      self.grid.resolution)
        changes = ChangedEdges(1)       # map -> odom holds still while the base does: sent when it moves
        while rate.sleep(self.ctx.stop):
            correction = self.localizer.map_to_odom
            if correction is not None:
                now = self.ctx.clock.now()
                transform = geometry.to_transform(correction)
                self.frames.add("map", "odom", now, transform)
                sent = changes.select(now, transform.translation[None], transform.quat[None])
                if sent:
                    publish_transforms(self.ctx.bus, [
                        transform_msg("map", "odom", round(t * 1e6), Transform.from_xyz_quat(xyz, quat))
                        for _, t, xyz, quat in sent])
        for server in self.servers:
            server.close()
        worker.join(timeout=2.0)

    # -- inputs ---------------------------------------------------------------
    def _on_odom(self, msg: odometry_t) -> None:
        if not (_finite(msg.pose.position) and _finite(msg.pose.orientation) and _finite(msg.linear_velocity)):
            self._warn.warn("odom", "ignored odometry with a number that is not finite")
            return
        try:
            transform = Transform.from_xyz_quat(msg.pose.position, msg.pose.orientation)
            pose = geometry.from_transform(transform)
        except ValueError as err:
            self._warn.warn("odom", f"ignored odometry: {err}")
            return
        velocity = np.array([msg.linear_velocity[0], msg.linear_velocity[1], msg.angular_velocity[2]])
        self.odometry.add(msg.header.utime / 1e6, pose, velocity)
        # The same edge robot_state puts on tf, so goals resolve against the newest odometry.
        self.frames.add("odom", "base_footprint", msg.header.utime / 1e6, transform)

    def _on_scan(self, msg: laser_scan_t) -> None:
        if not (_finite((msg.angle_min, msg.angle_increment, msg.range_min, msg.range_max))
                and msg.n == len(msg.ranges) > 0):
            self._warn.warn("scan", "ignored a laser scan with a bad angle, range limit or beam count")
            return
        with self._scan_ready:
            self._scan = msg
            self._scan_ready.notify_all()

    def _on_initial_pose(self, msg: base_pose_t) -> None:
        if msg.header.frame_id not in ("", "map"):
            self._warn.warn("initial", f"ignored an initial pose in frame '{msg.header.frame_id}': give it in 'map'")
            return
        if not (_finite(msg.pose.position) and _finite(msg.pose.orientation)
                and math.isfinite(msg.sigma_xy) and math.isfinite(msg.sigma_yaw)):
            self._warn.warn("initial", "ignored an initial pose with a number that is not finite")
            return
        try:
            pose = geometry.from_transform(Transform.from_xyz_quat(msg.pose.position, msg.pose.orientation))
        except ValueError as err:
            self._warn.warn("initial", f"ignored an initial pose: {err}")
            return
        # Unstamped, or stamped ahead of this clock (a sender on another time base): as of now.
        now = self.ctx.clock.now()
        stamp = min(msg.header.utime / 1e6, now) if msg.header.utime > 0 else now
        sigma_xy = msg.sigma_xy if msg.sigma_xy > 0 else INITIAL_SIGMA_XY_M
        sigma_yaw = msg.sigma_yaw if msg.sigma_yaw > 0 else INITIAL_SIGMA_YAW
        if self.localizer.set_pose(pose, stamp, sigma_xy, sigma_yaw):
            self.obstacles.clear()
            self.log.info("initial pose (%.2f, %.2f, %.1f deg)", pose[0], pose[1], math.degrees(pose[2]))
        else:
            self._warn.warn("initial", "ignored an initial pose: no odometry yet")

    # -- localization -----------------------------------------------------------
    def _laser_pose(self, frame: str) -> np.ndarray | None:
        """The laser's mounting in base_footprint (a static edge of the robot's frame tree)."""
        if frame not in self._laser_in_base:
            try:
                self._laser_in_base[frame] = geometry.from_transform(self.frames.lookup("base_footprint", frame))
            except (FrameError, ValueError) as err:
                self._warn.warn("laser", f"cannot place the laser yet: {err}")
                return None
        return self._laser_in_base[frame]

    def _localize_loop(self) -> None:
        last = -1
        clock = self.ctx.clock
        while not self.ctx.stop.is_set():
            with self._scan_ready:
                self._scan_ready.wait_for(lambda: self._scan is not None and self._scan.header.utime != last, 0.2)
                msg = self._scan
            if msg is None or msg.header.utime == last:
                continue
            last = msg.header.utime
            stamp = msg.header.utime / 1e6
            if not clock.wait_until(lambda: (self.odometry.latest() or (-1.0,))[0] >= stamp - 1e-6, 0.1,
                                    poll=0.002, stop=self.ctx.stop):
                continue
            laser = self._laser_pose(msg.header.frame_id)
            if laser is None:
                continue
            ranges = np.asarray(msg.ranges, dtype=float)
            args = (msg.angle_min, msg.angle_increment, msg.range_min, msg.range_max, laser)
            self._points = (stamp, scan_points(ranges, *args, max_beams=None))
            estimate = self.localizer.update(scan_points(ranges, *args), stamp)
            if estimate is None:
                continue
            if self._marking.is_set() and not estimate.lost:
                self._mark_obstacles(estimate.pose, laser, ranges, msg)
            self._publish_pose(estimate)

    def _mark_obstacles(self, pose: np.ndarray, laser: np.ndarray, ranges: np.ndarray, msg: laser_scan_t) -> None:
        every = max(len(ranges) // 160, 1)
        angles = msg.angle_min + msg.angle_increment * np.arange(len(ranges))
        self.obstacles.update(geometry.compose(pose, laser), angles[::every], ranges[::every])

    def _publish_pose(self, estimate: Estimate) -> None:
        msg = base_pose_t()
        msg.header.utime, msg.header.frame_id = int(round(estimate.stamp * 1e6)), "map"
        msg.pose = pose_msg(estimate.pose)
        msg.sigma_xy, msg.sigma_yaw = estimate.sigma_xy, estimate.sigma_yaw
        msg.match_fraction, msg.localized = estimate.inlier_fraction, not estimate.lost
        self.ctx.bus.publish(POSE_CHANNEL, msg)

    def points_now(self) -> np.ndarray:
        """The newest laser returns, moved into the base frame of the newest odometry."""
        latest, points = self.odometry.latest(), self._points
        if latest is None or points is None:
            return np.zeros((0, 2))
        then = self.odometry.at(points[0])
        if then is None:
            return points[1]
        return geometry.transform_points(geometry.relative(latest[1], then), points[1])

    def odometry_fresh(self) -> bool:
        """False while odometry lags (a loaded machine): the caller brakes; raises once it is gone."""
        latest = self.odometry.latest()
        age = self.ctx.clock.now() - latest[0] if latest is not None else math.inf
        if age > ODOM_LOST_S:
            raise Stop("aborted", f"no odometry for {ODOM_LOST_S:g} s: the base stopped")
        if age > ODOM_FRESH_S:
            self._warn.warn("odom late", f"odometry is {age:.2f} s old: braking until it catches up")
            return False
        return True

    # -- driving ----------------------------------------------------------------
    def drive(self, twist: np.ndarray) -> None:
        """One velocity command; only zero while the run-stop is engaged or the goal is cancelled."""
        goal = self._driving_goal
        if self.run_stop.engaged or (goal is not None and goal is self._halted_goal):
            twist = np.zeros(3)
        msg = twist_t()
        msg.header.utime, msg.header.frame_id = self.ctx.clock.now_utime(), "base_footprint"
        msg.linear, msg.angular = [float(twist[0]), float(twist[1]), 0.0], [0.0, 0.0, float(twist[2])]
        self.ctx.bus.publish("base/cmd_vel", msg)
        self._last_twist = np.asarray(twist, float)

    def _halt(self) -> None:
        """Zero twist now (the run-stop's callback, on the bus thread)."""
        if np.any(self._last_twist):
            self.drive(np.zeros(3))

    def _on_cancel(self, action: str, msg: goal_id_t) -> None:
        """A cancel of the goal that drives: zero twist at once, from the bus thread.

        The goal's own thread then stops the base properly; this saves its wake-up time.
        """
        goal = self._driving_goal
        if goal is None or action != self._driving_action:
            return
        by_id = msg.id == goal.id
        by_stamp_or_all = not msg.id and (msg.stamp <= 0 or goal.stamp <= msg.stamp)
        if by_id or by_stamp_or_all:
            self._halted_goal = goal
            self._halt()

    def stop_base(self) -> None:
        """Zero twist until odometry says the base stands still, then silence: the watchdog holds it."""
        deadline = self.ctx.clock.now() + STOP_WAIT_S
        while self.ctx.clock.now() < deadline:
            self.drive(np.zeros(3))
            if np.all(np.abs(self.odometry.velocity) < STOPPED_MPS):
                return
            self.ctx.clock.sleep(1.0 / REFINED_CONTROL_HZ)

    @contextlib.contextmanager
    def driving(self, action: str, handle: ServerGoalHandle) -> Iterator[Interrupt]:
        """The base for one goal: a goal of the other action is told to stop and waited for."""
        superseded = threading.Event()
        with self._owner_lock:
            previous, self._owner = self._owner, superseded
        if previous is not None:
            previous.set()
        if not self._drive_lock.acquire(timeout=5.0):
            raise Stop("aborted", "the base is still busy with the previous goal")
        interrupt = Interrupt(handle.cancel_requested.is_set, superseded.is_set, lambda: self.run_stop.engaged)
        self._driving_goal, self._driving_action = handle, action
        try:
            yield interrupt
        finally:
            self._driving_goal = None
            self.stop_base()
            self._drive_lock.release()

    def check_interrupt(self, handle: ServerGoalHandle, interrupt: Interrupt) -> None:
        if self.run_stop.engaged:
            raise Stop("aborted", "the run-stop is engaged: the base stopped")
        if handle.cancel_requested.is_set():
            raise Stop("preempted", "cancelled: the base stopped")
        if interrupt.is_set():
            raise Stop("preempted", "replaced by a newer base goal")

    def resolve(self, goal: navigate_goal_t, target: str) -> np.ndarray:
        """The goal's floor pose in `target`, by the frame tree as it is now."""
        local = Transform.from_xyz_quat(goal.pose.position, goal.pose.orientation)
        if goal.frame != target:
            local = self.frames.lookup(target, goal.frame, wait_s=FRAME_WAIT_S) * local
        return geometry.from_transform(local)

    # -- navigate ---------------------------------------------------------------
    def _navigate(self, handle: ServerGoalHandle) -> navigate_result_t | None:
        try:
            self._check_can_navigate()
            goal = self.resolve(handle.goal, "map")
            with self.driving(NAVIGATE.name, handle) as interrupt:
                self._marking.set()
                try:
                    return Navigation(self, handle, goal, interrupt).run()
                finally:
                    self._marking.clear()
        except Stop as stop:
            return self._end(handle, stop)
        except (FrameError, ValueError) as err:
            handle.abort(text=str(err))
            return None

    def _check_can_navigate(self) -> None:
        if self.run_stop.engaged:
            raise Stop("aborted", "the run-stop is engaged: release it first")
        joints = self.read_joints()
        if joints is None:
            raise Stop("aborted", "no joint states from the robot, so the arms cannot be checked: "
                                  "is sim_bridge running?")
        arms = {side: arm_state(joints, side) for side in SIDES}
        if any(state != "tucked" for state in arms.values()):
            raise Stop("aborted", f"arms are not tucked (left: {arms['left']}, right: {arms['right']}): "
                                  "tuck them first")
        deadline = time.monotonic() + FIRST_FIX_WAIT_S
        while ((self.localizer.estimate is None or self.localizer.pose_now() is None)
               and time.monotonic() < deadline and not self.run_stop.engaged):
            time.sleep(0.05)
        estimate = self.localizer.estimate
        if estimate is None or self.localizer.pose_now() is None:
            raise Stop("aborted", "not localized yet: no laser scan has matched the map "
                                  f"(set the pose on {INITIAL_POSE_CHANNEL})")
        if estimate.lost:
            raise Stop("aborted", f"localization is lost (only {estimate.inlier_fraction:.0%} of the laser "
                                  f"returns match the map): set the pose on {INITIAL_POSE_CHANNEL}")

    def _end(self, handle: ServerGoalHandle, stop: Stop) -> None:
        if stop.outcome == "preempted":
            handle.preempted(text=stop.text)
        else:
            handle.abort(text=stop.text)
        return None

    # -- navigate_refined -------------------------------------------------------
    def _navigate_refined(self, handle: ServerGoalHandle) -> navigate_result_t | None:
        try:
            if self.run_stop.engaged:
                raise Stop("aborted", "the run-stop is engaged: release it first")
            latest = self.odometry.latest()
            if latest is None or self.ctx.clock.now() - latest[0] > ODOM_LOST_S:
                raise Stop("aborted", "no odometry from the base: is sim_bridge running?")
            goal = self.resolve(handle.goal, "odom")
            distance = float(np.hypot(*(goal[:2] - latest[1][:2])))
            if distance > REFINED_MAX_M:
                raise Stop("aborted", f"navigate_refined moves at most {REFINED_MAX_M:g} m, blind to obstacles; "
                                      f"this goal is {distance:.2f} m away: use navigate")
            with self.driving(NAVIGATE_REFINED.name, handle) as interrupt:
                return self._refine(handle, goal, interrupt)
        except Stop as stop:
            return self._end(handle, stop)
        except (FrameError, ValueError) as err:
            handle.abort(text=str(err))
            return None

    def _refine(self, handle: ServerGoalHandle, goal: np.ndarray, interrupt: Interrupt) -> navigate_result_t:
        clock = self.ctx.clock
        dt = 1.0 / REFINED_CONTROL_HZ
        limiter = RateLimiter(REFINED_LIMITS, dt)
        start = self.odometry.latest()[1]
        budget = (float(np.hypot(*(goal[:2] - start[:2]))) / REFINED_LIMITS.speed
                  + abs(geometry.wrap(goal[2] - start[2])) / REFINED_LIMITS.turn + 10.0)
        started, inside_since = clock.now(), None
        rate, feedback_every, tick = clock.rate(REFINED_CONTROL_HZ), int(REFINED_CONTROL_HZ / FEEDBACK_HZ), 0
        while True:
            rate.sleep(interrupt)
            self.check_interrupt(handle, interrupt)
            if not self.odometry_fresh():
                self.drive(limiter(np.zeros(3)))
                continue
            _, pose = self.odometry.latest()
            error_xy = float(np.hypot(*(goal[:2] - pose[:2])))
            error_yaw = abs(geometry.wrap(goal[2] - pose[2]))
            if error_xy < REFINED_SETTLE_XY_M and error_yaw < REFINED_SETTLE_YAW_RAD:
                break
            if error_xy < REFINED_XY_M and error_yaw < REFINED_YAW_RAD:
                inside_since = clock.now() if inside_since is None else inside_since
                if clock.now() - inside_since > SETTLE_TIMEOUT_S:
                    break
            if clock.now() - started > budget:
                raise Stop("aborted", f"did not reach the goal in {budget:.0f} s: {error_xy * 100:.1f} cm and "
                                      f"{math.degrees(error_yaw):.1f} deg away (pushing against something?)")
            self.drive(limiter(settle_twist(pose, goal, REFINED_LIMITS)))
            tick += 1
            if tick % feedback_every == 0:
                handle.publish_feedback(feedback("aligning", "odom", pose, error_xy, error_yaw, 0))
        self.stop_base()
        _, pose = self.odometry.latest()
        return result("odom", goal, pose, 0.0, 0)


def feedback(state: str, frame: str, pose: np.ndarray, distance: float, yaw: float,
             recoveries: int) -> navigate_feedback_t:
    msg = navigate_feedback_t()
    msg.state, msg.frame, msg.pose = state, frame, pose_msg(pose)
    msg.distance_remaining, msg.yaw_remaining, msg.recoveries = distance, yaw, recoveries
    return msg


def result(frame: str, goal: np.ndarray, pose: np.ndarray, path_length: float, recoveries: int) -> navigate_result_t:
    msg = navigate_result_t()
    msg.frame, msg.goal, msg.pose = frame, pose_msg(goal), pose_msg(pose)
    msg.position_error = float(np.hypot(*(goal[:2] - pose[:2])))
    msg.yaw_error = abs(geometry.wrap(goal[2] - pose[2]))
    msg.path_length, msg.recoveries = path_length, recoveries
    return msg


class Navigation:
    """One navigate goal: plan, follow, recover (replan, rotate, clear), or say why not."""

    def __init__(self, service: BaseService, handle: ServerGoalHandle, goal: np.ndarray,
                 interrupt: Interrupt) -> None:
        self.service, self.handle, self.goal, self.interrupt = service, handle, goal, interrupt
        self.clock = service.ctx.clock
        self.recoveries_used = 0
        self.path_length = 0.0
        self._feedback_due = 0.0

    def pose(self) -> np.ndarray:
        estimate = self.service.localizer.estimate
        if estimate is not None and estimate.lost:
            raise Stop("aborted", f"localization lost while driving (only {estimate.inlier_fraction:.0%} of the "
                                  f"laser returns match the map): set the pose on {INITIAL_POSE_CHANNEL}")
        return self.service.localizer.pose_now()

    def run(self) -> navigate_result_t:
        problem = self.service.static_costmap.goal_problem(self.goal)
        if problem:
            raise Stop("aborted", problem)      # no recovery makes room in a wall
        pending = list(RECOVERIES)
        while True:
            self.service.check_interrupt(self.handle, self.interrupt)
            self._feedback("planning", self.pose(), 0.0)
            costmap = self.costmap()
            plan = costmap.plan(self.pose(), self.goal)
            if isinstance(plan, Plan):
                self.path_length = plan.length_m
                outcome, why, progressed = self.follow(plan, costmap)
                if outcome == "reached":
                    return result("map", self.goal, self.pose(), self.path_length, self.recoveries_used)
                if outcome == "replan":
                    continue
                if progressed:
                    pending = list(RECOVERIES)
            else:
                why = plan
            if not pending:
                raise Stop("aborted", f"{why}; recoveries tried: {', '.join(RECOVERIES)}")
            recovery = pending.pop(0)
            self.recoveries_used += 1
            self.service.log.info("navigate: %s; recovery: %s", why, recovery)
            self.recover(recovery)

    def costmap(self) -> Costmap:
        marked = self.service.obstacles.snapshot()
        return Costmap(self.service.grid, marked if marked.any() else None)

    def follow(self, plan: Plan, costmap: Costmap) -> tuple[str, str, bool]:
        """Drives the plan: ("reached" | "replan" | "blocked" | "no progress", why, progressed)."""
        service, clock = self.service, self.clock
        dt = 1.0 / CONTROL_HZ
        follower = PathFollower(plan.points, self.goal, lambda pose: costmap.clearance_at(pose[:2]))
        limiter = RateLimiter(Limits(), dt)
        rate = clock.rate(CONTROL_HZ)
        start_metric = best = math.inf
        best_at = last_check = clock.now()
        inside_since: float | None = None
        while True:
            rate.sleep(self.interrupt)
            service.check_interrupt(self.handle, self.interrupt)
            if not service.odometry_fresh():
                service.drive(limiter(np.zeros(3)))     # blind for a moment: brake, and wait
                continue
            pose = self.pose()
            wanted, phase = follower.twist(pose)
            error_xy = float(np.hypot(*(self.goal[:2] - pose[:2])))
            error_yaw = abs(geometry.wrap(self.goal[2] - pose[2]))
            remaining = follower.remaining(pose)
            if phase == "aligning":
                within = error_xy < XY_TOLERANCE_M and error_yaw < YAW_TOLERANCE_RAD
                inside_since = (clock.now() if inside_since is None else inside_since) if within else None
                timed_out = inside_since is not None and clock.now() - inside_since > SETTLE_TIMEOUT_S
                if (error_xy < SETTLE_XY_M and error_yaw < SETTLE_YAW_RAD) or timed_out:
                    if self._confirm_at_goal(loose=timed_out):
                        return "reached", "", True
                    limiter.reset()
                    continue
            twist = limiter(wanted)
            speed = float(np.hypot(twist[0], twist[1]))
            horizon = min(COLLISION_HORIZON_S, (error_xy + 0.05) / speed) if speed > 1e-3 else COLLISION_HORIZON_S
            chosen = safe_twist(service.points_now(), twist, horizon) if np.any(np.abs(twist) > 1e-4) else twist
            if chosen is None:
                service.stop_base()
                service.log.info("navigate: blocked at (%.2f, %.2f, %.0f deg) driving %s", pose[0], pose[1],
                                 math.degrees(pose[2]), np.round(twist, 2))
                return "blocked", "the laser sees an obstacle in the way that the map does not show", \
                    start_metric - best > 0.5
            limiter.last = chosen
            service.drive(chosen)
            metric = remaining + 0.3 * error_yaw
            start_metric = metric if start_metric == math.inf else start_metric
            if metric < best - PROGRESS_M:
                best, best_at = metric, clock.now()
            elif clock.now() - best_at > PROGRESS_TIMEOUT_S:
                service.stop_base()
                return "no progress", f"no progress toward the goal for {PROGRESS_TIMEOUT_S:g} s", False
            if clock.now() - last_check > PATH_CHECK_PERIOD_S:
                last_check = clock.now()
                if self._path_blocked(follower, pose):
                    return "replan", "", True
            self._feedback(phase, pose, remaining)

    def _confirm_at_goal(self, loose: bool) -> bool:
        """Stopped, does a scan taken since still put the base on the goal? (Not just odometry.)"""
        self.service.stop_base()
        stopped_at = self.clock.now()
        fresh = self.clock.wait_until(lambda: (self.service.localizer.estimate is not None
                                               and self.service.localizer.estimate.stamp > stopped_at),
                                      CONFIRM_WAIT_S, stop=self.interrupt)
        self.service.check_interrupt(self.handle, self.interrupt)
        pose = self.pose()
        error_xy = float(np.hypot(*(self.goal[:2] - pose[:2])))
        error_yaw = abs(geometry.wrap(self.goal[2] - pose[2]))
        xy, yaw = (XY_TOLERANCE_M, YAW_TOLERANCE_RAD) if loose else (1.5 * SETTLE_XY_M, 1.5 * SETTLE_YAW_RAD)
        return fresh and error_xy < xy and error_yaw < yaw

    def _path_blocked(self, follower: PathFollower, pose: np.ndarray) -> bool:
        """Whether newly seen obstacles now lie on the path ahead."""
        marked = self.service.obstacles.snapshot()
        if not marked.any():
            return False
        costmap = Costmap(self.service.grid, marked)
        ahead = follower.ahead(pose, PATH_CHECK_SKIP_M, PATH_CHECK_AHEAD_M)
        if not len(ahead):
            return False
        cells = self.service.grid.to_cell(ahead)
        return bool(np.any(costmap.lethal[cells[:, 0], cells[:, 1]]))

    def recover(self, recovery: str) -> None:
        service = self.service
        if recovery == "clear":
            service.obstacles.clear()
        elif recovery == "rotate":
            room = self.costmap().clearance_at(self.pose()[:2])
            if room < CIRCUMSCRIBED_RADIUS_M + FOOTPRINT_PADDING_M:
                service.log.info("navigate: no room to rotate in place (%.2f m clear)", room)
                return
            self._rotate_in_place(2 * math.pi)

    def _rotate_in_place(self, angle: float) -> None:
        service, clock = self.service, self.clock
        rate = clock.rate(CONTROL_HZ)
        limiter = RateLimiter(Limits(), 1.0 / CONTROL_HZ)
        turned, last_yaw = 0.0, self.pose()[2]
        while turned < angle:
            rate.sleep(self.interrupt)
            service.check_interrupt(self.handle, self.interrupt)
            pose = self.pose()
            turned += abs(geometry.wrap(pose[2] - last_yaw))
            last_yaw = pose[2]
            twist = limiter(np.array([0.0, 0.0, min(ROTATE_RPS, 2.0 * (angle - turned) + 0.1)]))
            if predicted_collision(service.points_now(), twist):
                break
            service.drive(twist)
            self._feedback("recovering: rotate", pose, math.nan)
        service.stop_base()

    def _feedback(self, state: str, pose: np.ndarray, remaining: float) -> None:
        now = self.clock.now()
        if now < self._feedback_due:
            return
        self._feedback_due = now + 1.0 / FEEDBACK_HZ
        yaw = abs(geometry.wrap(self.goal[2] - pose[2]))
        self.handle.publish_feedback(feedback(state, "map", pose, remaining, yaw, self.recoveries_used))
