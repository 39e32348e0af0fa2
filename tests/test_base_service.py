"""Base navigation against the real processes: sim_bridge, robot_state and services.base.

One launched set serves the whole module (the robot is put at random room poses through the
bridge's evaluation-only reset, and told where it is like a person clicking "2D pose
estimate"). Ground truth is read here, by the test, never by the service.
"""
from __future__ import annotations

import math
import random
from dataclasses import dataclass, field
from typing import Callable, Iterator

import numpy as np
import pytest

from homes import map_file
from homes.occupancy import OccupancyMap
from lcmtypes import (
    base_pose_t,
    goal_id_t,
    ground_truth_t,
    joint_command_t,
    laser_scan_t,
    odometry_t,
    reset_robot_goal_t,
    run_stop_t,
)
from pr2_description import ARM_JOINTS, TUCK_PRESETS
from rosco.actions import ActionClient, GoalStatus
from rosco.bus import Bus
from rosco.channels import NAVIGATE, NAVIGATE_REFINED, RESET_ROBOT
from rosco.clock import Clock
from rosco.frames import Transform, TransformBuffer
from services.base import POSE_CHANNEL, geometry
from services.base.client import BaseClient
from services.base.motion import predicted_collision, safe_twist
from services.base.obstacles import ObstacleLayer
from services.base.planner import Costmap, Plan
from services.robot_io import JointStates, arm_state
from sim_bridge.base import STOP_DECEL_MPS2
from sim_bridge.build_map import build
from tests.support import Processes, free_udpm_url, wait_for

RTF = "2"
XY_TOLERANCE_M, YAW_TOLERANCE_DEG = 0.05, 3.0
REFINED_XY_M, REFINED_YAW_DEG = 0.01, 1.0
LOCALIZATION_MAX_M = 0.03
STOPPED_MPS = 0.01
LOST_TIMEOUT_S = 3.0
# Stand-off poses in front of the home's mechanisms (mechanisms.yaml / people.yaml comments).
TRIALS = [
    ("living_room", 1, (2.5, 6.8, 90.0)),       # bedroom drawers
    ("kitchen", 2, (4.35, 1.1, 0.0)),           # living-room light switch
    ("bedroom", 3, (7.6, 1.3, 0.0)),            # fridge
    ("living_room", 4, (5.65, 2.9, 180.0)),     # kitchen light switch
    ("kitchen", 5, (1.8, 1.66, 180.0)),         # hand-off to the person on the couch
]


def _pose(msg_pose) -> np.ndarray:
    return geometry.from_transform(Transform.from_xyz_quat(msg_pose.position, msg_pose.orientation))


@dataclass
class Robot:
    """The launched set as the tests see it."""

    bus: Bus
    clock: Clock
    base: BaseClient
    resets: ActionClient
    joints: JointStates
    truth: list[ground_truth_t] = field(default_factory=list)
    odom: list[odometry_t] = field(default_factory=list)
    estimates: list[base_pose_t] = field(default_factory=list)

    def truth_message_after(self, t: float) -> ground_truth_t:
        """A ground truth stamped after sim time `t`."""
        assert wait_for(lambda: self.truth and self.truth[-1].header.utime / 1e6 > t, 10)
        return self.truth[-1]

    def truth_after(self, t: float) -> np.ndarray:
        """The true pose, stamped after sim time `t`."""
        return _pose(self.truth_message_after(t).robot_pose)

    def speed(self) -> float:
        v = self.odom[-1].linear_velocity
        return math.hypot(v[0], v[1])

    def reset_to(self, room: str | None = None, seed: int = 0) -> np.ndarray:
        """A random collision-free pose in `room` (else the home's start); the service is told where."""
        goal = reset_robot_goal_t()
        goal.room, goal.random, goal.seed = room or "", room is not None, seed
        reset = self.resets.call(goal, timeout=30)
        assert reset.status is GoalStatus.SUCCEEDED, reset.text
        truth = self.truth_message_after(self.clock.now() + 0.05)
        pose, stamp = _pose(truth.robot_pose), truth.header.utime
        # A person's click is a few centimetres and degrees off; the localizer finds the rest.
        rng = random.Random(seed)
        guess = pose + np.array([rng.uniform(-0.04, 0.04), rng.uniform(-0.04, 0.04), math.radians(rng.uniform(-3, 3))])
        self.base.set_initial_pose(*guess, stamp_utime=stamp, sigma_xy=0.05, sigma_yaw=0.05)

        def close(msg) -> bool:
            return (msg.localized and msg.header.utime > stamp
                    and np.hypot(*(_pose(msg.pose)[:2] - pose[:2])) < 0.02)
        assert self.base.wait_for_estimate(close, 20), "the localizer did not settle on the initial pose"
        return pose

    def command_arm(self, preset: str) -> None:
        side = "left" if preset.startswith("l_") else "right"
        msg = joint_command_t()
        msg.name = list(ARM_JOINTS[side])
        msg.position = [TUCK_PRESETS[preset][n] for n in msg.name]
        msg.velocity, msg.max_effort = [0.0] * 7, [0.0] * 7
        msg.n = 7
        self.bus.publish("joint_command", msg)

    def run_stop(self, engaged: bool) -> None:
        msg = run_stop_t()
        msg.engaged, msg.source = engaged, "test"
        self.bus.publish("run_stop", msg)


@pytest.fixture(scope="module")
def robot(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Robot]:
    url = free_udpm_url()  # one port for the whole module
    env = {"LCM_DEFAULT_URL": url, "ROSCO_HOME": str(tmp_path_factory.mktemp("rosco_home"))}
    procs = Processes()
    try:
        procs.python("-m", "sim_bridge", "--rtf", RTF, "--seed", "11", env=env)
        procs.python("-m", "services.robot_state", env=env)
        procs.python("-m", "services.base", env=env)
        with Bus("base-test", url=url) as bus:
            clock = Clock(bus)
            # Patient clients: on a loaded machine a process can miss the sim's pace for a moment.
            robot = Robot(bus, clock, BaseClient(bus, clock, lost_timeout=LOST_TIMEOUT_S),
                          ActionClient(bus, clock, RESET_ROBOT, lost_timeout=LOST_TIMEOUT_S), JointStates(bus, clock))
            bus.subscribe("sim/ground_truth", ground_truth_t, robot.truth.append)
            bus.subscribe("base/odom", odometry_t, robot.odom.append)
            bus.subscribe(POSE_CHANNEL, base_pose_t, robot.estimates.append)
            assert robot.base.wait_for_estimate(lambda m: m.localized, 60), "the base service never localized"
            yield robot
            robot.base.close()
            robot.resets.close()
    finally:
        procs.stop_all()


def localization_errors(robot: Robot, since: float) -> list[tuple[float, str]]:
    """Estimate (base/pose) against ground truth at the same stamps (the laser and the truth share ticks)."""
    truths = {m.header.utime: _pose(m.robot_pose) for m in list(robot.truth) if m.header.utime / 1e6 > since}
    errors = []
    for estimate in list(robot.estimates):
        truth = truths.get(estimate.header.utime)
        if truth is not None:
            pose = _pose(estimate.pose)
            errors.append((float(np.hypot(*(pose[:2] - truth[:2]))),
                           f"t={estimate.header.utime / 1e6:.2f} truth {truth.round(3)} estimate {pose.round(3)} "
                           f"match {estimate.match_fraction:.2f}"))
    return errors


def tf_pose(robot: Robot) -> np.ndarray:
    """map -> odom -> base_footprint as any process's frame tree sees it."""
    frames = TransformBuffer(robot.bus, robot.clock)
    try:
        assert wait_for(lambda: frames.can_transform("map", "base_footprint"), 10)
        return geometry.from_transform(frames.lookup("map", "base_footprint"))
    finally:
        frames.close()


def _errors(expected: np.ndarray, actual: np.ndarray) -> tuple[float, float]:
    return float(np.hypot(*(expected[:2] - actual[:2]))), abs(math.degrees(geometry.wrap(expected[2] - actual[2])))


def test_the_committed_map_is_the_one_the_home_gives():
    fresh, committed = build("default"), OccupancyMap.load(map_file("default"))
    assert committed.shape == fresh.shape and committed.origin == pytest.approx(fresh.origin)
    assert np.array_equal(committed.laser, fresh.laser), "run `python -m sim_bridge.build_map --home default`"
    assert np.array_equal(committed.obstacle, fresh.obstacle)
    assert committed.start_pose == pytest.approx(fresh.start_pose)


def test_the_laser_marks_an_unmapped_obstacle_and_plans_go_around_it():
    grid = OccupancyMap.load(map_file("default"))
    start, goal = np.array([4.0, 2.0, 0.0]), np.array([6.5, 2.0, 0.0])
    direct = Costmap(grid).plan(start, goal)
    assert isinstance(direct, Plan) and direct.length_m < 3.0      # through the kitchen doorway
    # A laser at (4.0, 2.0) looking east sees something standing in the doorway (x = 5).
    layer = ObstacleLayer(grid)
    angles = np.radians(np.linspace(-30, 30, 61))
    layer.update(np.array([4.0, 2.0, 0.0]), angles, 1.0 / np.cos(angles))
    blocked = Costmap(grid, layer.snapshot()).plan(start, goal)
    assert isinstance(blocked, str) and "no collision-free path" in blocked
    # Beams that now pass through the doorway clear it again.
    layer.update(np.array([4.0, 2.0, 0.0]), angles, np.full(len(angles), np.inf))
    assert isinstance(Costmap(grid, layer.snapshot()).plan(start, goal), Plan)


def test_the_footprint_check_stops_only_for_what_the_motion_would_hit():
    ahead = np.array([[0.6, y] for y in np.linspace(-0.2, 0.2, 9)])     # 14 cm in front of the nose
    assert predicted_collision(ahead, np.array([0.5, 0.0, 0.0]))
    assert not predicted_collision(ahead, np.array([-0.3, 0.0, 0.0]))   # backing away
    assert not predicted_collision(ahead, np.array([0.0, 0.3, 0.0]))    # sliding sideways past it
    beside = np.array([[0.0, 0.36], [0.2, 0.36], [-0.2, 0.36]])         # 3.5 cm off the left side
    assert predicted_collision(beside, np.array([0.0, 0.0, 1.0]))       # a turn swings a corner into it
    assert safe_twist(beside, np.array([0.3, 0.0, 1.0])) is not None    # going straight on is free


def test_navigation_from_random_room_poses_ends_within_tolerance(robot: Robot):
    results, localization, at_rest = [], [], []
    for room, seed, (x, y, yaw_deg) in TRIALS:
        robot.reset_to(room, seed)
        started = robot.clock.now()
        goal = np.array([x, y, math.radians(yaw_deg)])
        handle = robot.base.navigate(*goal, timeout=90)
        assert handle.status is GoalStatus.SUCCEEDED, f"{room} seed {seed} -> {goal}: {handle.text}"
        reached = robot.truth_after(robot.clock.now())
        results.append(_errors(goal, reached))
        localization += localization_errors(robot, started)
        at_rest.append(_errors(reached, tf_pose(robot))[0])
    errors = [e for e, _ in localization]
    worst = max(localization)
    print(f"navigation errors (cm, deg): {[(round(e * 100, 1), round(a, 2)) for e, a in results]}; "
          f"localization while driving: p95 {np.percentile(errors, 95) * 100:.1f} cm, "
          f"max {worst[0] * 100:.1f} cm over {len(errors)} samples; on tf at rest (cm): {[round(e * 100, 1) for e in at_rest]}")
    assert max(r[0] for r in results) < XY_TOLERANCE_M and max(r[1] for r in results) < YAW_TOLERANCE_DEG
    assert len(errors) > 100 and worst[0] < LOCALIZATION_MAX_M, worst[1]
    assert max(at_rest) < LOCALIZATION_MAX_M


def test_refined_navigation_moves_relative_to_the_robot_within_a_centimetre(robot: Robot):
    robot.reset_to()        # the home's start, in the open middle of the living room
    # Odometry only: the turn is off by the wheels' yaw scale error (3 % with this seed), so turns are small.
    for dx, dy, dyaw_deg in [(0.3, 0.1, 10.0), (-0.2, -0.05, -5.0), (0.04, 0.0, 0.0)]:
        start = robot.truth_after(robot.clock.now())
        handle = robot.base.navigate_refined(dx, dy, math.radians(dyaw_deg), timeout=60)
        assert handle.status is GoalStatus.SUCCEEDED, handle.text
        assert handle.result.frame == "odom" and handle.result.position_error < 0.005
        expected = geometry.compose(start, np.array([dx, dy, math.radians(dyaw_deg)]))
        error_xy, error_yaw = _errors(expected, robot.truth_after(robot.clock.now()))
        print(f"refined ({dx}, {dy}, {dyaw_deg} deg): {error_xy * 1000:.1f} mm, {error_yaw:.2f} deg")
        assert error_xy < REFINED_XY_M and error_yaw < REFINED_YAW_DEG
    far = robot.base.navigate_refined(1.5, 0.0, 0.0, timeout=10)
    assert far.status is GoalStatus.ABORTED and "at most 1 m" in far.text and "use navigate" in far.text


def test_navigate_with_an_untucked_arm_aborts_with_the_reason(robot: Robot):
    robot.command_arm("l_arm_untucked")
    try:
        assert wait_for(lambda: arm_state(robot.joints.position, "left") == "untucked", 20)
        handle = robot.base.navigate(3.0, 2.0, 0.0, timeout=10)
        assert handle.status is GoalStatus.ABORTED
        assert handle.text == "arms are not tucked (left: untucked, right: tucked): tuck them first"
    finally:
        robot.command_arm("l_arm_tucked")
    assert wait_for(lambda: arm_state(robot.joints.position, "left") == "tucked", 20)


def test_bad_goals_are_refused_with_a_reason(robot: Robot):
    unknown = robot.base.navigate(0.0, 0.0, 0.0, frame="kitchen_tabel", timeout=10)
    assert unknown.status is GoalStatus.ABORTED and "unknown frame 'kitchen_tabel'" in unknown.text
    in_table = robot.base.navigate(1.4, 0.42, 0.0, timeout=10)
    assert in_table.status is GoalStatus.ABORTED and "too close to an obstacle" in in_table.text
    no_frame = robot.base.navigate(1.0, 1.0, 0.0, frame="", timeout=10)
    assert no_frame.status is GoalStatus.REJECTED and "no frame" in no_frame.text
    # Nonsense on the service's inputs is ignored; it stays localized.
    robot.base.set_initial_pose(math.nan, 1.0, 0.0)
    scan = laser_scan_t()
    scan.angle_increment, scan.n, scan.ranges = math.inf, 1, [1.0]
    robot.bus.publish("base/scan", scan)
    since = robot.clock.now_utime()
    assert robot.base.wait_for_estimate(lambda m: m.header.utime > since + 500_000 and m.localized, 10)


def _on_the_wire(robot: Robot, channel: str, msg_type: type, send: Callable[[], None],
                 mine: Callable[[object], bool]) -> float:
    """Sends, and returns the sim time at which the message went out.

    Read when this process's bus hands the message back to it: every clock message sent before
    has been handled by then, so this process's own lag does not count against the service.
    """
    seen: list[float] = []
    sub = robot.bus.subscribe(channel, msg_type, lambda m: mine(m) and seen.append(robot.clock.now()))
    try:
        send()
        assert wait_for(lambda: seen, 5)
    finally:
        robot.bus.unsubscribe(sub)
    return seen[0]


def _moving_fast(robot: Robot, speed: float) -> bool:
    return bool(robot.odom) and robot.speed() > speed


def _stop_time(robot: Robot, since: float) -> float:
    """Sim seconds from `since` to the first odometry at rest."""
    def first_at_rest():
        for msg in list(robot.odom):
            if msg.header.utime / 1e6 > since and math.hypot(*msg.linear_velocity[:2]) < STOPPED_MPS:
                return msg.header.utime / 1e6 - since
        return None
    assert wait_for(lambda: first_at_rest() is not None, 10)
    return first_at_rest()


def test_cancel_stops_the_base_as_fast_as_it_can_brake(robot: Robot):
    robot.reset_to()
    handle = robot.base.send_navigate(7.6, 1.3, 0.0)
    assert wait_for(lambda: _moving_fast(robot, 0.3) or handle.is_done, 40)
    speed = robot.speed()
    cancelled_at = _on_the_wire(robot, NAVIGATE.channel("cancel"), goal_id_t, handle.cancel,
                                lambda m: m.id == handle.id)
    assert handle.wait(10) and handle.status is GoalStatus.PREEMPTED, handle.text
    took = _stop_time(robot, cancelled_at)
    # Within 0.1 s the base brakes with its wheels' full force; stopping from v takes v / that on
    # top (docs/base.md: no PR2 stops a walking-pace base in 0.1 s).
    braking = speed / STOP_DECEL_MPS2
    print(f"cancel at {speed:.2f} m/s: stopped after {took * 1000:.0f} ms (braking alone takes {braking * 1000:.0f} ms)")
    assert took <= 0.1 + braking
    # A refined move is slow: it stops within 0.1 s outright.
    refined = robot.base.send_navigate_refined(0.5, 0.0, 0.0)
    assert wait_for(lambda: _moving_fast(robot, 0.1) or refined.is_done, 20)
    cancelled_at = _on_the_wire(robot, NAVIGATE_REFINED.channel("cancel"), goal_id_t, refined.cancel,
                                lambda m: m.id == refined.id)
    assert refined.wait(10) and refined.status is GoalStatus.PREEMPTED, refined.text
    assert _stop_time(robot, cancelled_at) <= 0.1


def test_run_stop_aborts_navigation_and_the_base_stops(robot: Robot):
    robot.reset_to()
    handle = robot.base.send_navigate(2.5, 6.8, math.radians(90))
    assert wait_for(lambda: _moving_fast(robot, 0.2) or handle.is_done, 40)
    try:
        engaged_at = _on_the_wire(robot, "run_stop", run_stop_t, lambda: robot.run_stop(True),
                                  lambda m: m.engaged)
        assert handle.wait(10) and handle.status is GoalStatus.ABORTED and "run-stop" in handle.text, handle.text
        assert _stop_time(robot, engaged_at) <= 0.1
        refused = robot.base.navigate(2.5, 6.8, math.radians(90), timeout=10)
        assert refused.status is GoalStatus.ABORTED and "release it first" in refused.text
    finally:
        robot.run_stop(False)


def test_a_goal_sent_as_the_set_comes_up_waits_for_the_first_scan_match():
    """Regression: `rosco run --launch` sends navigate before the first scan has matched the map."""
    import threading
    from types import SimpleNamespace

    from services.base.service import BaseService

    service = BaseService.__new__(BaseService)  # only what the check reads
    tucked = {**TUCK_PRESETS["l_arm_tucked"], **TUCK_PRESETS["r_arm_tucked"]}
    service.run_stop = SimpleNamespace(engaged=False)
    service.read_joints = lambda: tucked
    localizer = service.localizer = SimpleNamespace(estimate=None, pose_now=lambda: localizer.estimate)
    fix = threading.Timer(0.5, lambda: setattr(localizer, "estimate", SimpleNamespace(lost=False)))
    fix.start()
    service._check_can_navigate()  # waits for the fix instead of aborting "not localized yet"
    assert localizer.estimate is not None


def test_the_base_starts_where_ROSCO_START_POSE_parks_the_robot():
    from rosco.errors import UserError
    from services.base.__main__ import named_start_pose

    assert named_start_pose("default", "bedroom_drawers") == (2.5, 6.2, 90.0)
    assert named_start_pose("default", "1.5,2,-90") == (1.5, 2.0, -90.0)
    with pytest.raises(UserError, match="ROSCO_START_POSE='kitchn'"):
        named_start_pose("default", "kitchn")
