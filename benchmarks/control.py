"""How the robot moves: halting on cancel, straight Cartesian lines, where navigation ends.

A private launched set (sim_bridge at 2x real time, robot_state, arm, base) on its own LCM port
($LCM_DEFAULT_URL if set). Every figure is measured against what the simulator knows, never
against what a service reports: joint states (the simulated joints themselves) and the
evaluation-only ground truth `sim/ground_truth` (the true base pose), which only this process
reads. All times are sim time.

- halt_ms: a joint trajectory swings both shoulders (peak 0.75 rad/s) and is cancelled while
  the arms move faster than 0.4 rad/s; from the cancel on the wire (this process hears its own
  cancel message) to the first joint state with every arm joint below 0.01 rad/s.
- cartesian_line_error_mm: position priority moves the left gripper 15 cm in a random
  direction (x >= 0: forward of its ready pose) in free space, orientation kept; the tool
  frame's largest distance from the straight line, by forward kinematics of every joint state
  during the move.
- nav_goal_error_cm: from a random pose in a room (the bridge's reset; the base told where it
  is as a person clicks it, a few cm and degrees off) navigate to a stand-off pose in front of
  a mechanism; true final pose vs the goal.
- refined_goal_error_cm: from a random room pose, navigate_refined by a random move of up to
  25 cm and 10 degrees that keeps clear of the map's obstacles; true final pose vs the start
  pose composed with the move.
- base_halt_ms: navigate cancelled at more than 0.3 m/s; cancel on the wire to odometry below
  0.01 m/s (docs/base.md: the base brakes at 2.8 m/s², so this includes v / 2.8 m/s²).
"""
from __future__ import annotations

import collections
import math
import random
import sys
import time
from typing import Callable

import numpy as np
import pinocchio as pin

from benchmarks import processes
from homes import map_file
from homes.occupancy import OccupancyMap
from lcmtypes import goal_id_t, ground_truth_t, joint_state_t, odometry_t, reset_robot_goal_t
from pr2_description import ARM_JOINTS, READY_PRESETS, TOOL_FRAMES, TUCK_PRESETS
from rosco.actions import ActionClient, ClientGoalHandle, GoalStatus
from rosco.bus import Bus
from rosco.channels import JOINT_TRAJECTORY, NAVIGATE, RESET_ROBOT
from rosco.clock import Clock
from rosco.frames import Transform
from services.arm.client import ArmClient
from services.base import geometry
from services.base.client import BaseClient
from services.base.planner import CIRCUMSCRIBED_RADIUS_M, Costmap
from services.robot_state import RobotModel

DEFAULT_N = 5
RTF = "2"
ARMS = ARM_JOINTS["left"] + ARM_JOINTS["right"]
UNTUCKED = {**TUCK_PRESETS["l_arm_untucked"], **TUCK_PRESETS["r_arm_untucked"]}
# The left gripper in front of the chest at shoulder height, room to move every way (as in
# tests/test_arm_service.py): tool frame at (0.60, 0.28, 0.86) in base_footprint.
READY_LEFT = READY_PRESETS["l_arm_ready"]
HALTED_RAD_S, MOVING_RAD_S = 0.01, 0.4
HALTED_MPS, BASE_MOVING_MPS = 0.01, 0.3
LINE_M, LINE_SPEED_MPS = 0.15, 0.1
# (start room, goal x, y, yaw deg): stand-off poses in front of the home's mechanisms.
NAV_TRIALS = [("living_room", (4.35, 1.1, 0.0)), ("kitchen", (2.5, 6.8, 90.0)), ("bedroom", (7.6, 1.3, 0.0)),
              ("living_room", (5.65, 2.9, 180.0)), ("kitchen", (1.8, 1.66, 180.0))]
ROOMS = ("living_room", "kitchen", "bedroom")
REFINED_MAX_M, REFINED_MAX_DEG = 0.25, 10.0
REFINED_CLEARANCE_M = CIRCUMSCRIBED_RADIUS_M + 0.05
CLICK_ERROR_M, CLICK_ERROR_DEG = 0.04, 3.0


def _pose(msg_pose) -> np.ndarray:
    return geometry.from_transform(Transform.from_xyz_quat(msg_pose.position, msg_pose.orientation))


def _arm_speed(msg: joint_state_t) -> float:
    return max(abs(v) for n, v in zip(msg.name, msg.velocity) if n in ARMS)


def _distance_to_segment(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    u = np.clip((points - a) @ ab / (ab @ ab), 0.0, 1.0)
    return np.linalg.norm(points - (a + np.outer(u, ab)), axis=1)


class Rig:
    """The launched set as the benchmark sees it: clients, joint states, odometry, true poses."""

    def __init__(self, bus: Bus, clock: Clock) -> None:
        self.bus, self.clock = bus, clock
        # Patient clients: a loaded machine can starve a process for a moment.
        self.arm = ArmClient(bus, clock, server_timeout=60, lost_timeout=5.0)
        self.base = BaseClient(bus, clock, lost_timeout=5.0)
        self.resets = ActionClient(bus, clock, RESET_ROBOT, lost_timeout=5.0)
        self.states: collections.deque[joint_state_t] = collections.deque(maxlen=3000)
        self.odom: collections.deque[odometry_t] = collections.deque(maxlen=1000)
        self.truth: ground_truth_t | None = None
        self.model = RobotModel()
        self.costmap = Costmap(OccupancyMap.load(map_file("default")))
        bus.subscribe("joint_states", joint_state_t, self.states.append)
        bus.subscribe("base/odom", odometry_t, self.odom.append)
        bus.subscribe("sim/ground_truth", ground_truth_t, self._on_truth)

    def _on_truth(self, msg: ground_truth_t) -> None:
        self.truth = msg

    def close(self) -> None:
        self.arm.close()
        self.base.close()
        self.resets.close()

    def wait_ready(self, timeout: float = 90.0) -> bool:
        """Sim clock, joint states, true pose, and a localized base estimate."""
        if not self.clock.wait_for_sim(timeout):
            return False
        return self.base.wait_for_estimate(lambda m: m.localized and self.truth is not None and bool(self.states),
                                           timeout)

    def true_pose_after(self, t: float) -> np.ndarray:
        """The true base pose (x, y, yaw), from a ground truth stamped after sim time `t`."""
        if not _wait(lambda: self.truth is not None and self.truth.header.utime / 1e6 > t, 10):
            raise RuntimeError("no ground truth from the simulator")
        return _pose(self.truth.robot_pose)

    def tool(self, msg: joint_state_t, side: str = "left") -> Transform:
        """The tool frame in base_footprint by forward kinematics of one joint state."""
        self.model.set_positions(list(msg.name), list(msg.position))
        pin.framesForwardKinematics(self.model.model, self.model.data, self.model.q)
        data, model = self.model.data, self.model.model
        return Transform.from_matrix(data.oMf[model.getFrameId("base_footprint")].actInv(
            data.oMf[model.getFrameId(TOOL_FRAMES[side])]).homogeneous)

    def base_speed(self) -> float:
        return math.hypot(*self.odom[-1].linear_velocity[:2]) if self.odom else 0.0

    def cancel_on_the_wire(self, channel: str, handle: ClientGoalHandle) -> float:
        """Cancels `handle`; the sim time at which this process heard its own cancel on the bus
        (every clock message sent before it has been handled by then, so this process's own
        lag does not count against the service)."""
        heard: list[float] = []
        sub = self.bus.subscribe(channel, goal_id_t, lambda m: m.id == handle.id and heard.append(self.clock.now()))
        try:
            handle.cancel()
            if not _wait(lambda: heard, 5):
                raise RuntimeError(f"never heard the cancel on {channel}")
        finally:
            self.bus.unsubscribe(sub)
        return heard[0]

    def first_after(self, since: float, stamped: Callable[[], list], at_rest: Callable[[object], bool]) -> float:
        """Sim seconds from `since` to the first message (of `stamped()`) that is at rest."""
        def first() -> float | None:
            for msg in stamped():
                if msg.header.utime / 1e6 >= since and at_rest(msg):
                    return msg.header.utime / 1e6 - since
            return None
        if not _wait(lambda: first() is not None, 10):
            raise RuntimeError("the motion never came to rest")
        return first()

    def reset_to(self, room: str, seed: int) -> np.ndarray:
        """A random collision-free pose in `room`; the base is told it like a person's click."""
        goal = reset_robot_goal_t()
        goal.room, goal.random, goal.seed = room, True, seed
        done = self.resets.call(goal, timeout=30, server_timeout=30)
        if done.status is not GoalStatus.SUCCEEDED:
            raise RuntimeError(f"reset to {room}: {done.text}")
        truth = self.true_pose_after(self.clock.now() + 0.05)
        stamp = self.truth.header.utime
        rng = random.Random(seed)
        click = truth + np.array([rng.uniform(-CLICK_ERROR_M, CLICK_ERROR_M), rng.uniform(-CLICK_ERROR_M, CLICK_ERROR_M),
                                  math.radians(rng.uniform(-CLICK_ERROR_DEG, CLICK_ERROR_DEG))])
        self.base.set_initial_pose(*click, stamp_utime=stamp, sigma_xy=0.05, sigma_yaw=0.05)
        settled = self.base.wait_for_estimate(lambda m: m.localized and m.header.utime > stamp
                                              and np.hypot(*(_pose(m.pose)[:2] - truth[:2])) < 0.02, 30)
        if not settled:
            raise RuntimeError(f"the base did not localize at {truth.round(2)} in {room}")
        return truth


def _wait(predicate: Callable[[], object], timeout: float) -> bool:
    """A condition wait with a wall deadline (the sim keeps its own pace meanwhile)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.01)
    return bool(predicate())


def measure_halts(rig: Rig, n: int, say: Callable[..., None]) -> tuple[list[float], list[float]]:
    """(halt times s, fastest arm joint at the cancel rad/s) of cancelled swings. A swing that ended
    before its cancel took effect (a stalled machine) is not a halt: it is tried again."""
    halts, speeds = [], []
    for _ in range(2 * n):
        if len(halts) == n:
            break
        rig.arm.move_joints([(2.0, UNTUCKED)], timeout=60)
        handle = rig.arm.move_joints([(2.0, {"l_shoulder_pan_joint": 1.4, "r_shoulder_pan_joint": -1.4})], wait=False)
        if not _wait(lambda: _arm_speed(rig.states[-1]) > MOVING_RAD_S, 20):
            raise RuntimeError("the arms never moved")
        cancelled_at = rig.cancel_on_the_wire(JOINT_TRAJECTORY.channel("cancel"), handle)
        if not handle.wait(10) or handle.status is not GoalStatus.PREEMPTED:
            say(f"swing ended {handle.status.name} before its cancel: tried again")
            continue
        halts.append(rig.first_after(cancelled_at, lambda: list(rig.states), lambda m: _arm_speed(m) < HALTED_RAD_S))
        speeds.append(next(_arm_speed(m) for m in list(rig.states) if m.header.utime / 1e6 >= cancelled_at))
        say(f"halt from {speeds[-1]:.2f} rad/s: {halts[-1] * 1000:.0f} ms")
    return halts, speeds


def measure_lines(rig: Rig, n: int, rng: np.random.Generator, say: Callable[..., None]) -> tuple[list[float], list[float]]:
    """(max distance from the line m, final distance from the goal m) of random 15 cm lines."""
    errors, misses = [], []
    for _ in range(n):
        ready = rig.arm.move_joints([(2.0, {**TUCK_PRESETS["r_arm_untucked"], **READY_LEFT})], timeout=60)
        if ready.status is not GoalStatus.SUCCEEDED:
            raise RuntimeError(f"could not put the left arm at its ready pose: {ready.text}")
        rig.clock.sleep(0.3)                       # at rest: the line starts where the arm is
        start_pose = rig.tool(rig.states[-1])
        start = start_pose.translation
        direction = rng.normal(size=3)
        direction[0] = abs(direction[0])           # backwards the elbow meets its limit within 15 cm
        goal = start + direction / np.linalg.norm(direction) * LINE_M
        began = rig.clock.now()
        done = rig.arm.line_to("left", tuple(goal), tuple(start_pose.quat), frame="base_footprint",
                               linear_speed=LINE_SPEED_MPS, timeout=60)
        ended = rig.clock.now()
        if done.status is not GoalStatus.SUCCEEDED:
            raise RuntimeError(f"a line in free space did not succeed: {done.text}")
        track = np.array([rig.tool(m).translation for m in list(rig.states) if began <= m.header.utime / 1e6 <= ended])
        errors.append(float(_distance_to_segment(track, start, goal).max()))
        misses.append(float(np.linalg.norm(rig.tool(rig.states[-1]).translation - goal)))
        say(f"line to {np.round(goal, 3)}: {errors[-1] * 1000:.1f} mm off the line over {len(track)} states")
    return errors, misses


def measure_navigation(rig: Rig, n: int, say: Callable[..., None]) -> tuple[list[tuple[float, float]], int]:
    """([(xy m, yaw deg)] of succeeded navigations from random room poses, failures)."""
    errors, failed = [], 0
    for i in range(n):
        room, (x, y, yaw_deg) = NAV_TRIALS[i % len(NAV_TRIALS)]
        rig.reset_to(room, 100 + i)
        goal = np.array([x, y, math.radians(yaw_deg)])
        done = rig.base.navigate(*goal, timeout=180)
        if done.status is not GoalStatus.SUCCEEDED:
            failed += 1
            say(f"navigate from {room} to {goal.round(2)}: {done.status.name} {done.text}")
            continue
        errors.append(_errors(goal, rig.true_pose_after(rig.clock.now())))
        say(f"navigate from {room} to {goal.round(2)}: {errors[-1][0] * 100:.1f} cm, {errors[-1][1]:.2f} deg")
    return errors, failed


def _refined_move(rig: Rig, start: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A random small move whose path keeps the base clear of the map's obstacles."""
    for _ in range(200):
        angle, length = rng.uniform(-math.pi, math.pi), rng.uniform(0.05, REFINED_MAX_M)
        move = np.array([length * math.cos(angle), length * math.sin(angle),
                         math.radians(rng.uniform(-REFINED_MAX_DEG, REFINED_MAX_DEG))])
        path = [geometry.compose(start, move * f)[:2] for f in np.linspace(0.0, 1.0, 6)]
        if all(rig.costmap.clearance_at(xy) >= REFINED_CLEARANCE_M for xy in path):
            return move
    raise RuntimeError(f"no clear refined move from {start.round(2)}")


def measure_refined(rig: Rig, n: int, rng: np.random.Generator,
                    say: Callable[..., None]) -> tuple[list[tuple[float, float]], int]:
    """([(xy m, yaw deg)] of succeeded refined moves from random room poses, failures)."""
    errors, failed = [], 0
    for i in range(n):
        start = rig.reset_to(ROOMS[i % len(ROOMS)], 200 + i)
        move = _refined_move(rig, start, rng)
        done = rig.base.navigate_refined(*move, timeout=60)
        if done.status is not GoalStatus.SUCCEEDED:
            failed += 1
            say(f"refined {move.round(3)}: {done.status.name} {done.text}")
            continue
        errors.append(_errors(geometry.compose(start, move), rig.true_pose_after(rig.clock.now())))
        say(f"refined {move.round(3)}: {errors[-1][0] * 1000:.1f} mm, {errors[-1][1]:.2f} deg")
    return errors, failed


def measure_base_halts(rig: Rig, n: int, say: Callable[..., None]) -> tuple[list[float], list[float]]:
    """(halt times s, speed at the cancel m/s) of navigations cancelled at speed."""
    halts, speeds = [], []
    for i in range(n):
        rig.reset_to("living_room", 300 + i)
        handle = rig.base.send_navigate(7.6, 1.3, 0.0)        # into the kitchen: a long drive
        if not _wait(lambda: rig.base_speed() > BASE_MOVING_MPS or handle.is_done, 60) or handle.is_done:
            raise RuntimeError(f"the base never drove faster than {BASE_MOVING_MPS} m/s: {handle.text}")
        speeds.append(rig.base_speed())
        cancelled_at = rig.cancel_on_the_wire(NAVIGATE.channel("cancel"), handle)
        handle.wait(10)
        halts.append(rig.first_after(cancelled_at, lambda: list(rig.odom),
                                     lambda m: math.hypot(*m.linear_velocity[:2]) < HALTED_MPS))
        say(f"base halt from {speeds[-1]:.2f} m/s: {halts[-1] * 1000:.0f} ms")
    return halts, speeds


def _errors(expected: np.ndarray, actual: np.ndarray) -> tuple[float, float]:
    return (float(np.hypot(*(expected[:2] - actual[:2]))),
            abs(math.degrees(geometry.wrap(expected[2] - actual[2]))))


def _stat(values: list[float], q: float, scale: float, digits: int = 2) -> float | None:
    return round(float(np.percentile(values, q)) * scale, digits) if values else None


def run(n: int | None = None, quiet: bool = False) -> dict:
    samples = n or DEFAULT_N
    rng = np.random.default_rng(0)
    say = (lambda *a: None) if quiet else (lambda *a: print(*a, file=sys.stderr))
    # The home's default start (no $ROSCO_START_POSE): open floor for the arms.
    with processes.private_set([["-m", "sim_bridge", "--rtf", RTF, "--seed", "3"], ["-m", "services.robot_state"],
                                ["-m", "services.arm"], ["-m", "services.base"]],
                               env={"ROSCO_START_POSE": None}) as url:
        with Bus("bench-control", url) as bus:
            clock = Clock(bus)
            rig = Rig(bus, clock)
            try:
                if not rig.wait_ready():
                    raise RuntimeError("the launched set did not come up (sim clock, joint states, "
                                       "ground truth, a localized base)")
                untucked = rig.arm.tuck(False, False, timeout=120)
                if untucked.status is not GoalStatus.SUCCEEDED:
                    raise RuntimeError(f"could not untuck the arms: {untucked.text}")
                halts, halt_speeds = measure_halts(rig, samples, say)
                lines, line_misses = measure_lines(rig, samples, rng, say)
                tucked = rig.arm.tuck(True, True, timeout=120)
                if tucked.status is not GoalStatus.SUCCEEDED:
                    raise RuntimeError(f"could not tuck the arms for navigation: {tucked.text}")
                nav, nav_failed = measure_navigation(rig, samples, say)
                refined, refined_failed = measure_refined(rig, samples, rng, say)
                base_halts, base_speeds = measure_base_halts(rig, samples, say)
            finally:
                rig.close()
    result = {
        "benchmark": "control", "samples": samples, "rtf": float(RTF),
        "halt_ms_p50": _stat(halts, 50, 1e3, 1), "halt_ms_max": _stat(halts, 100, 1e3, 1),
        "halt_from_rad_s_p50": _stat(halt_speeds, 50, 1.0),
        "cartesian_line_error_mm_p95": _stat(lines, 95, 1e3), "cartesian_line_error_mm_max": _stat(lines, 100, 1e3),
        "cartesian_goal_error_mm_p50": _stat(line_misses, 50, 1e3),
        "nav_goal_error_cm_p50": _stat([e for e, _ in nav], 50, 100), "nav_goal_error_cm_max": _stat([e for e, _ in nav], 100, 100),
        "nav_yaw_error_deg_p50": _stat([a for _, a in nav], 50, 1.0), "nav_failed": nav_failed,
        "refined_goal_error_cm_p50": _stat([e for e, _ in refined], 50, 100),
        "refined_goal_error_cm_max": _stat([e for e, _ in refined], 100, 100),
        "refined_yaw_error_deg_p50": _stat([a for _, a in refined], 50, 1.0), "refined_failed": refined_failed,
        "base_halt_ms_p50": _stat(base_halts, 50, 1e3, 1), "base_halt_from_mps_p50": _stat(base_speeds, 50, 1.0),
    }
    # The contract: halt within 0.1 s, lines within 1 cm, navigation within 5 cm, refined within 1 cm.
    limits = {"halt_ms_p50": 100, "cartesian_line_error_mm_p95": 10, "nav_goal_error_cm_p50": 5,
              "refined_goal_error_cm_p50": 1}
    result["targets_met"] = (all(result[k] is not None and result[k] <= v for k, v in limits.items())
                             and not nav_failed and not refined_failed)
    return result
