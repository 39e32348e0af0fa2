"""The arm service against the real bridge: trajectories, tuck, Cartesian moves, cancel, run-stop.

One process set (sim_bridge at 2x real time, robot_state, services.arm) serves the whole
module on its own LCM port; each test first puts the arms where it needs them. The pure
parts (tuck ordering, key-frame checks, the joint arbiter) are tested without processes.
"""
from __future__ import annotations

import math
import os
import random
import subprocess
import threading
from dataclasses import dataclass
from typing import Iterator

import numpy as np
import pinocchio as pin
import pytest

from lcmtypes import joint_state_t, run_stop_t, tf_t
from pr2_description import ARM_JOINTS, HEAD_CAMERA_FRAME, READY_PRESETS, TOOL_FRAMES, TUCK_PRESETS, joint_limits
from rosco.actions import GoalStatus
from rosco.bus import Bus
from rosco.clock import Clock
from rosco.frames import Transform, TransformBuffer
from services.arm.client import ArmClient
from services.arm.motion import JointArbiter
from services.arm.trajectory import (
    MAX_ACCELERATION,
    GoalError,
    key_frame_matrix,
    key_frame_path,
    timing_problem,
)
from services.arm.tuck import plan
from services.robot_io import arm_state
from services.robot_state import RobotModel
from tests.support import Processes, wait_for

LEFT, RIGHT = ARM_JOINTS["left"], ARM_JOINTS["right"]
LIMITS = joint_limits()
UNTUCKED = {**TUCK_PRESETS["l_arm_untucked"], **TUCK_PRESETS["r_arm_untucked"]}
# The left gripper in front of the chest at shoulder height, pointing forward, with room to
# move in every direction: tool frame at (0.60, 0.28, 0.86) in base_footprint (torso down).
READY_LEFT = READY_PRESETS["l_arm_ready"]


# ---- without processes ----------------------------------------------------------------

def test_tuck_plan_follows_the_pr2_ordering():
    both = plan("untucked", "untucked", True, True)
    assert [(s.side, s.presets) for s in both] == [
        ("right", ("r_arm_up_traj",)), ("left", ("l_arm_tucked",)), ("right", ("r_arm_untucked",)),
        ("right", ("r_arm_approach", "r_arm_tucked"))]
    from_other = plan("other", "other", False, False)
    assert [(s.side, s.presets) for s in from_other] == [
        ("right", ("r_arm_up_traj",)), ("left", ("l_arm_untucked",)), ("right", ("r_arm_untucked",))]
    assert plan("tucked", "tucked", True, True) == []


def test_key_frames_are_checked_by_index_and_joint():
    current = {name: 0.0 for name in LEFT} | {"l_elbow_flex_joint": -1.0}
    with pytest.raises(GoalError, match=r"key frame 2: l_elbow_flex_joint = 0.3 rad is outside"):
        key_frame_matrix([(1.0, {"l_elbow_flex_joint": -0.5}), (2.0, {"l_elbow_flex_joint": 0.3})],
                         current, LIMITS, LEFT)
    with pytest.raises(GoalError, match=r"key frame 1: unknown joint 'l_elbow_joint'; did you mean"):
        key_frame_matrix([(1.0, {"l_elbow_joint": -0.5})], current, LIMITS, LEFT)
    with pytest.raises(GoalError, match=r"key frame 2: time_from_start 1 s must be after key frame 1"):
        key_frame_matrix([(1.0, {"l_elbow_flex_joint": -0.5}), (1.0, {"l_elbow_flex_joint": -0.6})],
                         current, LIMITS, LEFT)
    names, times, rows = key_frame_matrix([(1.0, {"l_elbow_flex_joint": -0.5}),
                                           (1.2, {"l_shoulder_pan_joint": 1.5})], current, LIMITS, LEFT)
    path = key_frame_path(names, np.array([current[n] for n in names]), times, rows, LIMITS)
    problem = timing_problem(path)
    assert problem and problem.startswith("key frame 2: the joints need"), problem
    # The elbow holds between key frames 1 and 2 (no overshoot of a path through them).
    assert np.allclose([path.position(t)[0] for t in np.linspace(1.0, 1.2, 5)], -0.5)


def test_key_frame_paths_pass_each_key_frame_on_time_within_velocity_and_acceleration_limits():
    """ruckig times every stretch: the asked times are kept, and no joint passes its velocity or
    acceleration limit (the old spline's acceleration jumped at every knot)."""
    names = ["r_shoulder_pan_joint", "r_elbow_flex_joint"]
    frames = np.radians([[-30, -90], [-60, -60], [-30, -90], [-60, -60]])
    times = [2.0, 2.8, 3.6, 4.4]
    path = key_frame_path(names, np.radians([0.0, -30.0]), times, frames, LIMITS)
    assert timing_problem(path) is None
    for t, frame in zip(times, frames):
        assert np.allclose(path.position(t), frame, atol=1e-6)
    ts = np.linspace(0.0, path.duration, 4001)
    velocities = np.array([path.velocity(t) for t in ts])
    accelerations = np.diff(velocities, axis=0) / np.diff(ts)[:, None]
    assert np.all(np.abs(velocities) <= [LIMITS[n].velocity for n in names])
    assert np.abs(accelerations).max() <= MAX_ACCELERATION * 1.01
    assert np.allclose(path.velocity(0.0), 0.0) and np.allclose(path.velocity(path.duration), 0.0)
    # Stopping at each key frame: straight lines in joint space (what safe_move checks).
    stops = key_frame_path(names, np.zeros(2), [1.5, 3.0], np.array([[0.5, -0.5], [0.2, -0.2]]), LIMITS,
                           stop_at_key_frames=True)
    for t in np.linspace(0.0, 1.5, 20):
        q = stops.position(t)
        assert abs(q[0] + q[1]) < 1e-6          # on the line from (0, 0) to (0.5, -0.5)
    assert np.allclose(stops.velocity(1.5), 0.0, atol=1e-6)


def test_a_slow_key_frame_spends_its_time_gently_not_in_a_dash_and_a_coast():
    """Regression: handoff's 4 s move to before the person's hand ran at the acceleration limit
    for a moment and then coasted (ruckig's minimum duration alone does that); the held pill box
    slipped in the gripper as the move ended, and the robot let it fall."""
    names = ARM_JOINTS["right"]
    start = np.array([TUCK_PRESETS["r_arm_untucked"][n] for n in names])
    goal = np.radians([[-30.7, 29.6, -58.1, -119.6, 174.7, -78.3, -131.1]])
    path = key_frame_path(names, start, [4.0], goal, LIMITS)
    assert path.duration == pytest.approx(4.0)
    ts = np.linspace(0.0, 4.0, 2001)
    velocities = np.array([path.velocity(t) for t in ts])
    accelerations = np.diff(velocities, axis=0) / np.diff(ts)[:, None]
    assert np.abs(accelerations).max() < 0.25 * MAX_ACCELERATION


@pytest.mark.parametrize("resting_tilt", [0.0, -1e-9, 1e-9])
def test_look_at_solves_from_a_head_resting_next_to_zero(resting_tilt):
    """Regression: a head at -1e-9 rad (as joint states report it) gave a zero first trust
    radius, so look_at aborted '24.7 deg off at the limits' in front of the living-room switch."""
    from services.arm.kinematics import Kinematics
    from services.arm.look_at import POINTING_TOLERANCE, solve
    positions = {name: 0.0 for name in LIMITS} | {"head_tilt_joint": resting_tilt}
    angles, left_over = solve(Kinematics(), positions, np.array([0.62, -0.18, 1.15]))
    assert left_over < POINTING_TOLERANCE
    assert angles[1] > 0.3          # tilted down at a point below the camera


def test_the_way_to_a_level_gripper_is_followed_and_solved():
    """Regression: velocity priority swiped every switch with the gripper 67 deg off level and
    reported every waypoint skipped. From the untucked arm the level pose needs the forearm
    turned over past the wrist's flex limit: damped least squares, clipped at that limit,
    stalled there. pink's QP steps keep the limits as constraints and follow the line."""
    from services.arm.cartesian import VP_ANGLE_TOLERANCE, VP_POSITION_TOLERANCE, tracks
    from services.arm.kinematics import ArmIk, Kinematics
    kin = Kinematics()
    others = {**TUCK_PRESETS["l_arm_tucked"], "torso_lift_joint": 0.2}
    untucked = np.array([TUCK_PRESETS["r_arm_untucked"][n] for n in ARM_JOINTS["right"]])
    ik = ArmIk(kin, "right", untucked)
    level = pin.SE3(np.eye(3), np.array([0.47, -0.18, 1.21]))      # before the living-room switch
    tolerance = (VP_POSITION_TOLERANCE, VP_ANGLE_TOLERANCE)
    assert tracks(ik, others, ik.tool_pose(others), level, 3.0, tolerance)
    solution = ik.solve(others, level)
    assert solution is not None
    error = pin.log6(ik.tool_pose(others, solution).actInv(level)).vector
    assert np.linalg.norm(error[:3]) < 0.001 and np.linalg.norm(error[3:]) < 0.01
    for name, angle in zip(ARM_JOINTS["right"], solution):
        assert LIMITS[name].lower <= angle <= LIMITS[name].upper, name
    # A small move from there is a straight line the steps follow.
    ik.theta, ik.posture = solution.copy(), solution.copy()
    nearby = pin.SE3(np.eye(3), np.array([0.55, -0.18, 1.15]))
    assert tracks(ik, others, level, nearby, 1.5, tolerance)
    assert ArmIk(kin, "right", untucked).solve(others, pin.SE3(np.eye(3), np.array([1.6, 0.0, 1.0]))) is None


def test_a_second_goal_on_the_same_joints_takes_them_over():
    arbiter = JointArbiter()
    first = arbiter.claim("arm/joint_trajectory", {"l_elbow_flex_joint", "l_shoulder_pan_joint"})
    threading.Timer(0.05, lambda: arbiter.release(first)).start()
    second = arbiter.claim("arm/tuck", {"l_elbow_flex_joint", "r_elbow_flex_joint"})
    assert first.taken_by == "arm/tuck" and first.released.is_set() and second.taken_by is None
    head = arbiter.claim("arm/look_at", {"head_pan_joint"})
    assert second.taken_by is None and head.taken_by is None


# ---- against the running process set ---------------------------------------------------

@dataclass
class Robot:
    bus: Bus
    clock: Clock
    tf: TransformBuffer
    arm: ArmClient
    states: list[joint_state_t]
    tf_stamps: list[float]

    def positions(self) -> dict[str, float]:
        return dict(zip(self.states[-1].name, self.states[-1].position))

    def go(self, positions: dict[str, float], duration: float = 2.0) -> None:
        done = self.arm.move_joints([(duration, positions)], timeout=60)
        assert done.status is GoalStatus.SUCCEEDED, done.text

    def pose(self, source: str, frame: str = "base_footprint") -> Transform:
        """A link's pose in another link now, by robot_state's forward kinematics of the newest
        joint states (tf itself can lag them by a few hundred ms on a loaded machine)."""
        model = RobotModel()
        model.set_positions(list(self.states[-1].name), list(self.states[-1].position))
        pin.framesForwardKinematics(model.model, model.data, model.q)
        placement = model.data.oMf[model.model.getFrameId(frame)].actInv(
            model.data.oMf[model.model.getFrameId(source)])
        return Transform.from_matrix(placement.homogeneous)

    def tool(self, side: str = "left", frame: str = "base_footprint") -> Transform:
        return self.pose(TOOL_FRAMES[side], frame)

    def tool_track(self, t0: float, t1: float, side: str = "left",
                   frame: str = "base_footprint") -> tuple[np.ndarray, np.ndarray]:
        """(stamps, tool frame positions) over [t0, t1] from tf's history, at the stamps
        robot_state published (between two of them tf interpolates each link on its own,
        which is not where the arm was)."""
        tool = TOOL_FRAMES[side]
        assert wait_for(lambda: self.tf_stamps and self.tf_stamps[-1] >= t1, 10), f"no {tool} on tf at {t1:.2f}"
        stamps = np.array([t for t in self.tf_stamps if t0 <= t <= t1])
        return stamps, np.array([self.tf.lookup(frame, tool, t).translation for t in stamps])


def _arm_speed(msg: joint_state_t) -> float:
    return max(abs(v) for n, v in zip(msg.name, msg.velocity) if n in LEFT or n in RIGHT)


def _distance_to_line(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    u = np.clip((points - a) @ ab / (ab @ ab), 0.0, 1.0)
    return np.linalg.norm(points - (a + np.outer(u, ab)), axis=1)


def _url() -> str:
    """A port for the module's process set, below the per-test ports of conftest (20000 up), so a
    per-test set started meanwhile (this or another run) never lands on it."""
    worker = os.environ.get("PYTEST_XDIST_WORKER", "gw0")
    index = int(worker[2:]) if worker[2:].isdigit() else 0
    return f"udpm://239.255.76.67:{10000 + (index * 2500 + random.randrange(2500)) % 10000}?ttl=0"


@pytest.fixture(scope="module")
def pr2() -> Iterator[Robot]:
    url = _url()
    procs = Processes()
    env = {"LCM_DEFAULT_URL": url}
    try:
        procs.python("-m", "sim_bridge", "--rtf", "2", "--seed", "5", env=env, stderr=subprocess.DEVNULL)
        procs.python("-m", "services.robot_state", env=env)
        procs.python("-m", "services.arm", env=env)
        with Bus("arm-test", url) as bus:
            clock = Clock(bus)
            states: list[joint_state_t] = []
            bus.subscribe("joint_states", joint_state_t, states.append)
            tf = TransformBuffer(bus, clock)
            tf_stamps: list[float] = []  # when robot_state published the arms' links
            bus.subscribe("tf", tf_t, lambda m: tf_stamps.extend(
                t.header.utime / 1e6 for t in m.transforms if t.child_frame_id == "l_wrist_roll_link"))
            assert clock.wait_for_sim(60), "no sim clock"
            assert tf.wait_for("base_footprint", "r_gripper_tool_frame", 60), "no robot frames on tf"
            # A loaded machine (parallel test runs) can starve a process for a while: be patient
            # before calling a goal lost.
            arm = ArmClient(bus, clock, server_timeout=60, lost_timeout=5.0)
            yield Robot(bus, clock, tf, arm, states, tf_stamps)
            arm.close()
    finally:
        procs.stop_all()


def test_joint_trajectory_reaches_each_key_frame(pr2):
    pr2.go(UNTUCKED)
    key_frames = [{"l_shoulder_pan_joint": 0.9, "l_elbow_flex_joint": -1.0, "r_shoulder_pan_joint": -0.9},
                  {"l_shoulder_lift_joint": 0.3, "l_wrist_flex_joint": -1.0, "r_elbow_flex_joint": -1.2},
                  {"l_shoulder_pan_joint": 0.2, "l_forearm_roll_joint": 1.0, "r_shoulder_lift_joint": 0.4}]
    # Each key frame is held for a moment (the same key frame twice). The arm reaches the key
    # frames if, in their order, some joint-state sample has every joint a key frame names
    # within tolerance. (Order, not clock time: on a loaded machine the arm pauses and resumes.)
    frames, t = [], 0.0
    for frame in key_frames:
        t += 1.5
        frames.append((t, frame))
        t += 0.8
        frames.append((t, frame))
    first = len(pr2.states)
    handle = pr2.arm.move_joints(frames, wait=False)
    assert handle.wait(60) and handle.status is GoalStatus.SUCCEEDED, handle.text
    run = [dict(zip(m.name, m.position)) for m in pr2.states[first:]]
    worst, cursor = 0.0, 0
    for frame in key_frames:
        errors = [max(abs(sample[name] - value) for name, value in frame.items()) for sample in run[cursor:]]
        closest = int(np.argmin(errors))
        worst, cursor = max(worst, errors[closest]), cursor + closest
    print(f"joint trajectory: worst key-frame error {math.degrees(worst):.3f} deg; "
          f"final max error {math.degrees(handle.result.max_error):.4f} deg")
    assert worst < math.radians(2.0)
    assert handle.result.max_error < math.radians(0.5)


def test_goals_outside_limits_or_in_unknown_frames_are_refused_clearly(pr2):
    outside = pr2.arm.move_joints([(1.0, {"l_elbow_flex_joint": -1.0}), (2.0, {"l_elbow_flex_joint": 0.4})],
                                  timeout=10)
    assert outside.status is GoalStatus.REJECTED
    assert "key frame 2: l_elbow_flex_joint = 0.4 rad is outside its limits" in outside.text
    too_fast = pr2.arm.move_joints([(0.2, {"r_shoulder_pan_joint": -2.0})], timeout=10)
    assert too_fast.status is GoalStatus.REJECTED
    assert too_fast.text.startswith("key frame 1: the joints need"), too_fast.text
    assert "allow at least" in too_fast.text
    line = pr2.arm.line_to("left", (0.5, 0.2, 1.0), frame="l_gripper_tool_frme", timeout=10)
    assert line.status is GoalStatus.REJECTED
    assert "unknown frame 'l_gripper_tool_frme'; did you mean 'l_gripper_tool_frame'" in line.text
    look = pr2.arm.look_at("kitchen_tabel", timeout=10)     # waited for (it may be on its way), then refused
    assert look.status is GoalStatus.ABORTED and "unknown frame 'kitchen_tabel'" in look.text
    chase = pr2.arm.waypoints("l_gripper_tool_frame", {"left": [(1.0, (0.1, 0, 0), (0, 0, 0, 1))]}, timeout=10)
    assert chase.status is GoalStatus.REJECTED and "moves with the arm" in chase.text


def test_tuck_and_untuck_from_arbitrary_poses(pr2):
    rng = np.random.default_rng(11)
    pose = {}
    for name in LEFT + RIGHT:
        limit = LIMITS[name]
        low, high = (-math.pi, math.pi) if limit.continuous else (limit.lower, limit.upper)
        if "shoulder_lift" in name:
            low, high = -0.4, 0.9  # keep the hands off the floor
        margin = 0.15 * (high - low)
        pose[name] = float(rng.uniform(low + margin, high - margin))
    pr2.go(pose, duration=2.5)
    assert arm_state(pr2.positions(), "left") == "other" and arm_state(pr2.positions(), "right") == "other"
    for left, right in ((True, True), (False, False), (True, False)):
        done = pr2.arm.tuck(left, right, move_duration=1.0, timeout=90)
        assert done.status is GoalStatus.SUCCEEDED, done.text
        want = {True: "tucked", False: "untucked"}
        assert (done.result.left_state, done.result.right_state) == (want[left], want[right])
        assert (done.result.left_tucked, done.result.right_tucked) == (left, right)
        assert arm_state(pr2.positions(), "left") == want[left]
        assert arm_state(pr2.positions(), "right") == want[right]


def test_position_priority_moves_in_a_straight_line(pr2):
    pr2.go({**TUCK_PRESETS["r_arm_untucked"], **READY_LEFT})
    # In base_footprint to an absolute goal (keeping the orientation), then 12 cm along the
    # gripper's own x axis (a relative move in the gripper frame).
    for frame, relative in (("base_footprint", False), ("l_gripper_tool_frame", True)):
        assert wait_for(lambda: _arm_speed(pr2.states[-1]) < 0.01, 10)
        start_pose = pr2.tool("left")
        start = start_pose.translation
        if relative:
            goal, target = (0.12, 0.0, 0.0), start_pose.apply([0.12, 0.0, 0.0])
            orientation = (0, 0, 0, 1)
        else:
            target = start + np.array([0.15, -0.08, 0.06])
            goal, orientation = tuple(target), tuple(start_pose.quat)
        began = pr2.clock.now()
        done = pr2.arm.line_to("left", goal, orientation, frame=frame, linear_speed=0.1, timeout=60)
        assert done.status is GoalStatus.SUCCEEDED, done.text
        _, track = pr2.tool_track(began, pr2.clock.now())
        deviation = _distance_to_line(track, start, target)
        end = pr2.tool("left").translation
        print(f"position priority in {frame}: max line error {deviation.max() * 1000:.1f} mm over "
              f"{len(track)} tf samples (server: {done.result.max_line_error * 1000:.1f} mm), "
              f"goal error {np.linalg.norm(end - target) * 1000:.1f} mm, {done.result.duration:.2f} s "
              f"(nominal {done.result.nominal_duration:.2f} s)")
        assert deviation.max() <= 0.01
        assert np.linalg.norm(end - target) < 0.01


def test_velocity_priority_follows_a_waypoint_schedule(pr2):
    pr2.go({**TUCK_PRESETS["r_arm_untucked"], **READY_LEFT})
    tool = pr2.tool("left", "torso_lift_link")
    offsets = [(0.05, 0.0, 0.0), (0.05, -0.06, 0.0), (0.0, -0.06, 0.05), (0.0, 0.0, 0.0)]
    points = [tool.translation + np.array(o) for o in offsets]
    began = pr2.clock.now()
    handle = pr2.arm.waypoints("torso_lift_link",
                               {"left": [(1.0 * (i + 1), p, tool.quat) for i, p in enumerate(points)]})
    assert handle.status is GoalStatus.SUCCEEDED, handle.text
    result = handle.result.arms[0]
    # In time (the server's verdict: each waypoint within 2 cm around its time) and in space
    # (the tool frame, sampled on tf, passes each waypoint and keeps to the path between them;
    # tf is sampled more sparsely and a little later than the server's own joint states).
    _, track = pr2.tool_track(began, pr2.clock.now() + 0.3, frame="torso_lift_link")  # tf lags a little
    corners = [tool.translation, *points]
    off_path = np.min([_distance_to_line(track, a, b) for a, b in zip(corners, corners[1:])], axis=0)
    misses, cursor = [], 0
    for point in points:
        distances = np.linalg.norm(track[cursor:] - point, axis=1)
        misses.append(float(distances.min()))
        cursor += int(distances.argmin())
    print(f"velocity priority: reached {result.reached} waypoints, skipped {list(result.skipped)}; tool frame "
          f"within {', '.join(f'{m * 1000:.0f}' for m in misses)} mm of the waypoints, "
          f"{off_path.max() * 1000:.1f} mm of the path "
          f"({len(track)} tf samples); final error {result.position_error * 1000:.1f} mm")
    assert result.arm == "left" and result.reached == len(points) and result.n_skipped == 0
    assert max(misses) < 0.03 and off_path.max() < 0.03


def test_cancel_stops_motion_within_a_tenth_of_a_second(pr2):
    # Measured from the test's clock at the cancel to the first joint state with every arm
    # joint below 0.05 rad/s. A loaded machine can stall any of the processes in between (or
    # the arm may be between two bursts of motion at the cancel): a try counts when the arms
    # were really moving at the cancel, and the best of up to four counts. Every try is printed.
    halts = []
    for _ in range(4):
        pr2.go(UNTUCKED)
        # Both shoulders swing out (peak 0.75 rad/s); cancelled on the way.
        handle = pr2.arm.move_joints([(2.0, {"l_shoulder_pan_joint": 1.4, "r_shoulder_pan_joint": -1.4})],
                                     wait=False)
        assert wait_for(lambda: _arm_speed(pr2.states[-1]) > 0.4, 20), "the arms never moved"
        cancelled_at = pr2.clock.now()
        handle.cancel()
        assert handle.wait(10) and handle.status is GoalStatus.PREEMPTED, handle.text
        assert wait_for(lambda: pr2.states[-1].header.utime / 1e6 > cancelled_at + 1.0, 10)
        after = [m for m in pr2.states if m.header.utime / 1e6 >= cancelled_at]
        stopped = next(m for m in after if _arm_speed(m) < 0.05).header.utime / 1e6 - cancelled_at
        moving = _arm_speed(after[0]) >= 0.3
        print(f"cancel at {_arm_speed(after[0]):.2f} rad/s -> every arm joint below 0.05 rad/s after "
              f"{stopped * 1000:.0f} ms sim{'' if moving else ' (not moving at the cancel: not counted)'}")
        if moving:
            halts.append(stopped)
            if stopped <= 0.1:
                break
    assert halts and min(halts) <= 0.1
    held = pr2.positions()
    assert wait_for(lambda: pr2.states[-1].header.utime / 1e6 > cancelled_at + 2.0, 10)
    assert max(abs(pr2.positions()[n] - held[n]) for n in LEFT + RIGHT) < math.radians(1.0)


def test_one_owner_per_joint_across_actions(pr2):
    pr2.go(UNTUCKED)
    first = pr2.arm.move_joints([(3.0, {"l_shoulder_pan_joint": 1.2})], wait=False)
    assert wait_for(lambda: _arm_speed(pr2.states[-1]) > 0.2, 20)
    head = pr2.arm.move_head([(1.0, 0.3, 0.3)], wait=False)        # other joints: both run
    tuck = pr2.arm.tuck(False, False, move_duration=1.0, wait=False)  # the same joints: takes over
    assert first.wait(10) and first.status is GoalStatus.PREEMPTED
    assert first.text == "'arm/tuck' took over the joints"
    assert tuck.wait(30) and tuck.status is GoalStatus.SUCCEEDED, tuck.text
    assert head.wait(10) and head.status is GoalStatus.SUCCEEDED, head.text


def test_run_stop_aborts_the_active_goal_and_refuses_new_ones(pr2):
    pr2.go(UNTUCKED)
    handle = pr2.arm.move_joints([(3.0, {"l_shoulder_pan_joint": 1.3, "r_shoulder_pan_joint": -1.3})],
                                 wait=False)
    assert wait_for(lambda: _arm_speed(pr2.states[-1]) > 0.3, 20)
    stop = run_stop_t()
    stop.engaged, stop.source = True, "test"
    try:
        pr2.bus.publish("run_stop", stop)
        assert handle.wait(10) and handle.status is GoalStatus.ABORTED
        assert handle.text == "run-stop engaged"
        engaged_at = pr2.clock.now()
        assert wait_for(lambda: pr2.states[-1].header.utime / 1e6 > engaged_at + 0.5, 10)
        assert _arm_speed(pr2.states[-1]) < 0.01
        refused = pr2.arm.tuck(True, True, timeout=10)
        assert refused.status is GoalStatus.REJECTED and refused.text.startswith("run-stop engaged")
    finally:
        stop.engaged = False
        pr2.bus.publish("run_stop", stop)
    assert wait_for(lambda: pr2.arm.spine(0.0, timeout=30).status is GoalStatus.SUCCEEDED, 20)


def test_spine_head_and_look_at(pr2):
    done = pr2.arm.spine(0.02, timeout=30)
    assert done.status is GoalStatus.SUCCEEDED, done.text
    assert done.result.height == pytest.approx(0.02, abs=0.002)
    head = pr2.arm.move_head([(0.8, 0.4, 0.2), (1.6, -0.3, 0.5)], timeout=30)
    assert head.status is GoalStatus.SUCCEEDED, head.text
    assert (head.result.pan, head.result.tilt) == (pytest.approx(-0.3, abs=0.01), pytest.approx(0.5, abs=0.01))
    look = pr2.arm.look_at("base_footprint", (1.5, -0.5, 0.4), timeout=30)
    assert look.status is GoalStatus.SUCCEEDED, look.text
    assert look.result.pointing_error < math.radians(2.0)
    camera = pr2.pose(HEAD_CAMERA_FRAME)
    to_target = np.array([1.5, -0.5, 0.4]) - camera.translation
    axis = camera.rotation.apply([0.0, 0.0, 1.0])
    assert math.degrees(math.acos(axis @ to_target / np.linalg.norm(to_target))) < 2.0
    spine = pr2.arm.spine(0.0, timeout=30)
    assert spine.status is GoalStatus.SUCCEEDED


def test_safe_move_goes_around_a_box_and_refuses_collisions(pr2):
    pr2.go({**TUCK_PRESETS["r_arm_untucked"], **READY_LEFT})
    target = {**READY_LEFT, "l_shoulder_pan_joint": 0.9}
    # Swinging the pan from 0.11 to 0.9 sweeps the gripper through (0.52, 0.52, 0.86) at pan 0.5.
    in_the_way = ("base_footprint", (0.52, 0.52, 0.86), (0, 0, 0, 1), (0.1, 0.1, 0.15))
    at_the_goal = ("base_footprint", (0.344, 0.717, 0.857), (0, 0, 0, 1), (0.05, 0.05, 0.05))
    in_the_palm = ("l_gripper_tool_frame", (-0.1, 0, 0), (0, 0, 0, 1), (0.05, 0.05, 0.05))
    holding = pr2.arm.safe_move(target, boxes=[in_the_palm], timeout=30)
    assert holding.status is GoalStatus.ABORTED and holding.text.startswith("starts in contact"), holding.text
    blocked = pr2.arm.safe_move(target, boxes=[at_the_goal], timeout=30)
    assert blocked.status is GoalStatus.ABORTED and blocked.text.startswith("the goal collides"), blocked.text
    began = pr2.clock.now()
    done = pr2.arm.safe_move(target, boxes=[in_the_way], timeout=90)
    assert done.status is GoalStatus.SUCCEEDED, done.text
    _, track = pr2.tool_track(began, pr2.clock.now())
    inside = np.all(np.abs(track - np.array(in_the_way[1])) < np.array(in_the_way[3]) / 2 + 0.01, axis=1)
    assert not inside.any(), "the tool frame went through the box"
    print(f"safe move: {done.result.planner}, {done.result.n_waypoints} waypoints, "
          f"planned in {done.result.planning_time:.2f} s")
    assert done.result.planner == "rrt_connect"
    assert max(abs(e) for e in done.result.error) < 0.01
