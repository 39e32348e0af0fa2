"""The sim bridge: base, servo loops, grippers and sensors in real physics, and as a process."""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from typing import Iterator

import cv2
import numpy as np
import pybullet as p
import pytest

from lcmtypes import ground_truth_t, joint_state_t, reset_robot_goal_t, snapshot_goal_t
from pr2_description import (
    BASE_LASER_FRAME,
    FINGERTIP_PAD_CELLS,
    HEAD_JOINTS,
    TOOL_FRAMES,
    TORSO_JOINT,
    TUCK_PRESETS,
    joint_limits,
)
from rosco.actions import ActionClient, GoalStatus
from rosco.bus import Bus
from rosco.channels import JOINT_STATES_HZ, RESET_ROBOT, SNAPSHOT
from rosco.clock import Clock
from rosco.errors import UserError
from sim_bridge.base import WATCHDOG_S, Pose2D
from sim_bridge.bridge import SimBridge
from sim_bridge.laser import RANGE_MIN_M
from tests.support import wait_for


@pytest.fixture(scope="module")
def bridge() -> Iterator[SimBridge]:
    """One simulated home for the in-process tests (each test leaves the robot at rest)."""
    sim = SimBridge(None, seed=7)
    yield sim
    sim.close()


def run_for(sim: SimBridge, seconds: float, every_step=None) -> None:
    for _ in range(int(round(seconds / sim.dt))):
        if every_step:
            every_step()
        sim.step()


def test_base_follows_velocity_commands_and_the_watchdog_stops_it(bridge):
    start = bridge.base.true_pose()
    run_for(bridge, 1.0, lambda: bridge.base.command(0.3, 0.0, 0.0, bridge.sim_time))
    moved = bridge.base.true_pose()
    assert 0.15 < moved.x - start.x < 0.35
    run_for(bridge, WATCHDOG_S + 0.5)  # no fresh command
    stopped = bridge.base.true_pose()
    run_for(bridge, 0.5)
    assert abs(bridge.base.true_pose().x - stopped.x) < 1e-3
    assert np.allclose(bridge.base.velocity, 0.0)


def test_odometry_drifts_like_wheels_but_stays_close(bridge):
    bridge.base.update_odometry()
    odom_start, true_start = bridge.base.odom, bridge.base.true_pose()
    run_for(bridge, 2.0, lambda: bridge.base.command(-0.3, 0.0, 0.2, bridge.sim_time))
    run_for(bridge, 0.6)
    bridge.base.update_odometry()
    true_move = math.hypot(bridge.base.true_pose().x - true_start.x, bridge.base.true_pose().y - true_start.y)
    odom_move = math.hypot(bridge.base.odom.x - odom_start.x, bridge.base.odom.y - odom_start.y)
    assert true_move > 0.3
    assert odom_move != pytest.approx(true_move, abs=1e-6), "odometry should not be the true motion"
    assert abs(odom_move - true_move) < 0.05 * true_move


def test_arm_servo_reaches_its_targets_within_effort_limits(bridge):
    untucked = TUCK_PRESETS["l_arm_untucked"]
    bridge.servos.command(list(untucked), list(untucked.values()), [0.0] * 7, [0.0] * 7)
    run_for(bridge, 3.0)
    q = bridge.servos.positions()
    errors = [abs(q[bridge.servos.by_name[n]] - v) for n, v in untucked.items()]
    assert max(errors) < math.radians(1.0)
    limits = joint_limits()
    msg = bridge.joint_states()
    for name, effort in zip(msg.name, msg.effort):
        if name in limits:
            assert abs(effort) <= limits[name].effort + 1e-6


def test_run_stop_halts_every_joint_and_the_base_within_one_tick(bridge):
    tucked = TUCK_PRESETS["l_arm_tucked"]
    bridge.servos.command(list(tucked), list(tucked.values()), [0.0] * 7, [0.0] * 7)
    run_for(bridge, 0.3, lambda: bridge.base.command(0.0, 0.2, 0.0, bridge.sim_time))
    assert np.linalg.norm(bridge.base.velocity) > 0.1
    bridge.set_run_stop(True)
    held = bridge.servos.positions()
    bridge.step()
    assert np.allclose(bridge.base.velocity, 0.0), "the base must stop within one tick"
    # Commands while engaged are ignored; motion dies out and nothing drifts.
    bridge._on_joint_command(_joint_command(list(tucked), [0.0] * 7))
    run_for(bridge, 1.0, lambda: bridge.base.command(0.0, 0.2, 0.0, bridge.sim_time))
    assert np.max(np.abs(bridge.servos.positions() - held)) < math.radians(2.0)
    states = p.getJointStates(bridge.pr2.body_id, [bridge.pr2.joint_index[n] for n in tucked],
                              physicsClientId=bridge.client)
    assert max(abs(s[1]) for s in states) < 0.01
    bridge.set_run_stop(False)
    run_for(bridge, WATCHDOG_S + 0.5)


def _joint_command(names, positions):
    from lcmtypes import joint_command_t

    msg = joint_command_t()
    msg.name, msg.position = names, positions
    msg.velocity, msg.max_effort = [0.0] * len(names), [0.0] * len(names)
    msg.n = len(names)
    return msg


def _box_between_fingers(sim: SimBridge, side: str, width: float) -> int:
    tool = sim.pr2.link_index[TOOL_FRAMES[side]]
    xyz, quat = p.getLinkState(sim.pr2.body_id, tool, physicsClientId=sim.client)[4:6]
    half = [0.03, width / 2, 0.03]
    shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=sim.client)
    box = p.createMultiBody(0.2, shape, -1, xyz, quat, physicsClientId=sim.client)
    p.changeDynamics(box, -1, lateralFriction=1.0, physicsClientId=sim.client)
    sim.home.graspable[box] = "test_box"
    return box


def test_gripper_closes_on_an_object_feels_it_and_carries_it(bridge):
    untucked = TUCK_PRESETS["r_arm_untucked"]
    bridge.servos.command(list(untucked), list(untucked.values()), [0.0] * 7, [0.0] * 7)
    gripper = bridge.grippers["right"]
    gripper.command(0.09, 50.0)
    run_for(bridge, 2.5)
    baseline = np.concatenate(gripper.pressures())
    box = _box_between_fingers(bridge, "right", 0.05)
    gripper.command(0.0, 40.0)
    run_for(bridge, 1.0)
    assert gripper.gap() == pytest.approx(0.05, abs=0.006)
    assert gripper.stalled
    left_tip, right_tip = gripper.pressures()
    pad = list(FINGERTIP_PAD_CELLS)
    assert left_tip[pad].sum() > baseline[pad].sum() + 5.0
    assert right_tip[pad].sum() > 5.0
    assert gripper.held_body(bridge.home.graspable) == "test_box"
    z_before = p.getBasePositionAndOrientation(box, physicsClientId=bridge.client)[0][2]
    bridge.servos.command(["r_shoulder_lift_joint"], [0.4], [0.0], [0.0])  # raise the hand
    run_for(bridge, 2.0)
    z_after = p.getBasePositionAndOrientation(box, physicsClientId=bridge.client)[0][2]
    assert z_after - z_before > 0.1, "the object should be carried up with the gripper"
    gripper.command(0.09, 50.0)
    run_for(bridge, 1.5)
    assert gripper.held_body(bridge.home.graspable) == ""
    p.removeBody(box, physicsClientId=bridge.client)
    del bridge.home.graspable[box]


def test_accelerometer_reads_gravity_at_rest_and_feels_a_bump(bridge):
    gripper = bridge.grippers["right"]
    run_for(bridge, 0.5)
    assert np.linalg.norm(gripper.acceleration) == pytest.approx(9.81, abs=0.3)
    palm = gripper.links.palm
    peaks = []

    def bump():
        p.applyExternalForce(bridge.pr2.body_id, palm, [0, 0, -300.0], [0, 0, 0], p.LINK_FRAME,
                             physicsClientId=bridge.client)

    for _ in range(6):
        bump()
        bridge.step()
        peaks.append(abs(np.linalg.norm(gripper.acceleration) - 9.81))
    assert max(peaks) > 3.0


def test_laser_measures_the_distance_to_a_wall(bridge):
    laser_link = bridge.pr2.link_index[BASE_LASER_FRAME]
    origin, quat = p.getLinkState(bridge.pr2.body_id, laser_link, physicsClientId=bridge.client)[4:6]
    yaw = p.getEulerFromQuaternion(quat)[2]
    distance = 1.5
    center = [origin[0] + (distance + 0.05) * math.cos(yaw), origin[1] + (distance + 0.05) * math.sin(yaw), 0.5]
    shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.05, 0.6, 0.5], physicsClientId=bridge.client)
    wall = p.createMultiBody(0, shape, -1, center, p.getQuaternionFromEuler([0, 0, yaw]),
                             physicsClientId=bridge.client)
    try:
        ranges = bridge.laser.scan()
        middle = ranges[len(ranges) // 2 - 2: len(ranges) // 2 + 2]
        assert np.all(np.abs(middle - distance) < 0.02)
        assert np.all(ranges[np.isfinite(ranges)] >= RANGE_MIN_M - 0.02)
    finally:
        p.removeBody(wall, physicsClientId=bridge.client)


def test_random_start_poses_are_collision_free_and_inside_the_room(bridge):
    region = bridge.home.site.robot_start.regions["kitchen"]
    poses = [bridge.random_start("kitchen", seed) for seed in range(3)]
    for pose in poses:
        assert region[0] <= pose.x <= region[2] and region[1] <= pose.y <= region[3]
    assert len({round(pose.x, 3) for pose in poses}) == 3
    bridge.base.teleport(bridge.start_pose)


def test_start_poses_by_name_or_numbers_and_a_clear_error_otherwise(bridge):
    assert bridge._start("bedroom_drawers") == Pose2D(2.5, 6.2, math.radians(90))
    assert bridge._start("1.5,2,-90") == Pose2D(1.5, 2.0, math.radians(-90))
    with pytest.raises(UserError, match=r"--start-pose 'kitchn': give x,y,yaw_deg .* bedroom_drawers"):
        bridge._start("kitchn")


def test_start_holding_hands_the_object_to_the_gripper_and_it_closes_on_it(bridge):
    with pytest.raises(UserError, match=r"--start-holding 'middle:pill_box': give side:object, side 'left' or 'right'"):
        bridge._start_holding("middle:pill_box")
    with pytest.raises(UserError, match=r"no graspable object 'pill_bx'; it has: pill_box"):
        bridge._start_holding("right:pill_bx")
    sim = SimBridge(None, seed=1, start_pose="person", start_holding="right:pill_box")
    try:
        gripper, box = sim.grippers["right"], next(b for b, n in sim.home.graspable.items() if n == "pill_box")
        head = [p.getJointState(sim.pr2.body_id, sim.pr2.joint_index[j], physicsClientId=sim.client)[0]
                for j in HEAD_JOINTS]
        assert np.degrees(head) == pytest.approx([-31, 26], abs=0.1)   # the pose's head_deg, at its tag
        run_for(sim, 2.0)
        # Held out between the open fingers first: the fingertips touch nothing (their baseline).
        assert gripper.gap() > 0.085 and json.loads(sim.ground_truth().held_json)["right"] == ""
        run_for(sim, 2.0)
        assert json.loads(sim.ground_truth().held_json) == {"left": "", "right": "pill_box"}
        assert gripper.stalled and gripper.gap() == pytest.approx(0.06, abs=0.005)
        # Only the gripper holds it now: it goes where the hand goes.
        z_before = p.getBasePositionAndOrientation(box, physicsClientId=sim.client)[0][2]
        sim.servos.command(["r_shoulder_lift_joint"], [0.6], [0.0], [0.0])
        run_for(sim, 2.0)
        assert p.getBasePositionAndOrientation(box, physicsClientId=sim.client)[0][2] - z_before > 0.05
        assert json.loads(sim.ground_truth().held_json)["right"] == "pill_box"
        # The fingers are one linkage (as on the PR2): a shove across the grip does not push the
        # object off-centre, one finger out and the other in.
        tool = p.getLinkState(sim.pr2.body_id, sim.pr2.link_index[TOOL_FRAMES["right"]],
                              physicsClientId=sim.client)[5]
        across = 30.0 * np.array(p.getMatrixFromQuaternion(tool)).reshape(3, 3)[:, 1]

        def shove():
            at = p.getBasePositionAndOrientation(box, physicsClientId=sim.client)[0]
            p.applyExternalForce(box, -1, across.tolist(), at, p.WORLD_FRAME, physicsClientId=sim.client)

        run_for(sim, 0.5, shove)
        run_for(sim, 0.5)
        left, right = (s[0] for s in gripper.finger_states())
        assert left == pytest.approx(right, abs=0.002)
    finally:
        sim.close()


@pytest.fixture
def bridge_process(processes):
    proc = processes.python("-m", "sim_bridge", "--rtf", "1.0", "--seed", "3", stderr=subprocess.PIPE, text=True)
    yield proc


def test_bridge_process_streams_joint_states_at_rate_and_answers_snapshots(bridge_process):
    stamps: list[int] = []
    truth: list[ground_truth_t] = []
    with Bus("bridge-test") as bus:
        bus.subscribe("joint_states", joint_state_t, lambda m: stamps.append(m.header.utime))
        bus.subscribe("sim/ground_truth", ground_truth_t, truth.append)
        clock = Clock(bus)
        assert clock.wait_for_sim(30), "no sim clock from the bridge"
        first = len(stamps)
        assert wait_for(lambda: len(stamps) > first and stamps[-1] - stamps[first] >= 2_000_000, 30)
        window = stamps[first:]
        rate = (len(window) - 1) / ((window[-1] - window[0]) / 1e6)
        assert rate == pytest.approx(JOINT_STATES_HZ, rel=0.05)

        snapshots = ActionClient(bus, clock, SNAPSHOT)
        goal = snapshot_goal_t()
        goal.camera, goal.with_depth = "head_rgbd", True
        shot = snapshots.call(goal, timeout=30, server_timeout=10)
        assert shot.status is GoalStatus.SUCCEEDED, shot.text
        rgb = cv2.imdecode(np.frombuffer(bytes(shot.result.rgb.data), np.uint8), cv2.IMREAD_COLOR)
        depth = cv2.imdecode(np.frombuffer(bytes(shot.result.depth.data), np.uint8), cv2.IMREAD_UNCHANGED)
        assert rgb.shape == (480, 640, 3) and depth.shape == (480, 640) and depth.dtype == np.uint16
        assert shot.result.rgb.info.K[0] == 525.0 and shot.result.depth.format == "png16_mm"
        assert np.count_nonzero(depth) > 0.5 * depth.size
        goal.camera, goal.with_depth = "head_hires", False
        hires = snapshots.call(goal, timeout=30)
        image = cv2.imdecode(np.frombuffer(bytes(hires.result.rgb.data), np.uint8), cv2.IMREAD_COLOR)
        assert hires.status is GoalStatus.SUCCEEDED and image.shape == (960, 1280, 3)
        goal.camera = "fisheye"
        assert snapshots.call(goal, timeout=10).status is GoalStatus.REJECTED

        resets = ActionClient(bus, clock, RESET_ROBOT)
        reset = reset_robot_goal_t()
        reset.room, reset.random, reset.seed = "bedroom", True, 5
        moved = resets.call(reset, timeout=30)
        assert moved.status is GoalStatus.SUCCEEDED
        x, y = moved.result.pose.position[:2]
        assert wait_for(lambda: truth and abs(truth[-1].robot_pose.position[0] - x) < 0.05, 10)
        assert json.loads(truth[-1].lights_json)["bedroom"] in (True, False)
        snapshots.close()
        resets.close()


def test_no_service_reads_the_ground_truth():
    """Ground truth is for evaluation only: no service, block or behavior may subscribe to it."""
    from pathlib import Path

    repo = Path(__file__).resolve().parents[1]
    offenders = [str(path.relative_to(repo)) for folder in ("services", "executive", "learning")
                 for path in (repo / folder).rglob("*.py")
                 if "ground_truth" in path.read_text() or "reset_robot" in path.read_text()]
    assert offenders == []


def test_servos_respect_joint_position_and_velocity_limits(bridge):
    limits = joint_limits()
    torso = bridge.servos.by_name[TORSO_JOINT]
    start = bridge.servos.positions()[torso]
    bridge.servos.command([TORSO_JOINT, "l_elbow_flex_joint"], [5.0, 1.0], [0.0, 0.0], [0.0, 0.0])
    assert bridge.servos.targets[torso] == limits[TORSO_JOINT].upper
    run_for(bridge, 1.0)
    lifted = bridge.servos.positions()[torso] - start
    assert 0.005 < lifted <= limits[TORSO_JOINT].velocity * 1.0 + 0.002
    elbow = bridge.servos.positions()[bridge.servos.by_name["l_elbow_flex_joint"]]
    assert elbow <= limits["l_elbow_flex_joint"].upper + math.radians(1.0)
    bridge.servos.command([TORSO_JOINT], [start], [0.0], [0.0])
    tucked = TUCK_PRESETS["l_arm_tucked"]
    bridge.servos.command(list(tucked), list(tucked.values()), [0.0] * 7, [0.0] * 7)
    run_for(bridge, 2.0)


def test_flipping_the_light_switch_in_the_running_bridge_darkens_the_head_camera(bridge):
    switch = bridge.home.mechanisms["living_light"]
    assert bridge.home.room("living_room").light_on and switch.state()["on"]

    def mean_intensity() -> float:
        shot = bridge.snapshot("head_rgbd", with_depth=False)
        return float(cv2.imdecode(np.frombuffer(bytes(shot.rgb.data), np.uint8), cv2.IMREAD_GRAYSCALE).mean())

    lit = mean_intensity()
    point, direction = switch.press_local["off"]

    def press() -> None:
        state = p.getLinkState(switch.body, switch.JOINT, physicsClientId=bridge.client)
        rotation = np.array(p.getMatrixFromQuaternion(state[5])).reshape(3, 3)
        world_point, _ = p.multiplyTransforms(state[4], state[5], point, [0, 0, 0, 1])
        p.applyExternalForce(switch.body, switch.JOINT, (rotation @ np.array(direction) * 6.0).tolist(),
                             world_point, p.WORLD_FRAME, physicsClientId=bridge.client)

    run_for(bridge, 0.5, press)
    run_for(bridge, 0.5)
    assert not switch.state()["on"] and not bridge.home.room("living_room").light_on
    dark = mean_intensity()
    assert dark < 0.7 * lit, f"mean intensity {lit:.0f} -> {dark:.0f}"
    switch_back = switch.press_local["on"]
    point, direction = switch_back
    run_for(bridge, 0.5, press)
    run_for(bridge, 0.5)
    assert bridge.home.room("living_room").light_on


@pytest.mark.parametrize("torque, yields", [(3.0, False), (8.0, True)])
def test_a_joint_yields_only_to_more_than_its_effort_limit(bridge, torque, yields):
    """Regression: with PyBullet sub-steps every motor pushed twice its effort limit."""
    joint, effort = "l_shoulder_pan_joint", 5.0
    index = bridge.servos.by_name[joint]
    hold = float(bridge.servos.positions()[index])
    bridge.servos.command([joint], [hold], [0.0], [effort])
    pan_link = bridge.pr2.link_index["l_shoulder_pan_link"]
    run_for(bridge, 1.0, lambda: p.applyExternalTorque(bridge.pr2.body_id, pan_link, [0, 0, torque],
                                                       p.WORLD_FRAME, physicsClientId=bridge.client))
    moved = abs(bridge.servos.positions()[index] - hold)
    limits = joint_limits()[joint]
    bridge.servos.command([joint], [hold], [0.0], [limits.effort])
    run_for(bridge, 2.0)
    assert bool(moved > math.radians(5.0)) is yields, f"moved {math.degrees(moved):.1f} deg under {torque} N m"


def test_gui_without_a_display_is_a_clear_error():
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"} | {"ROSCO_GUI": "1"}
    done = subprocess.run([sys.executable, "-m", "sim_bridge"], env=env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert "needs a display, and DISPLAY is not set" in done.stderr and "Traceback" not in done.stderr


def test_the_accelerometer_streams_every_sample_in_batches_in_order(bridge_process):
    """100 Hz of samples, ACCEL_BATCH per message (as the PR2's AccelerometerState): none lost,
    none repeated, the newest at the header's time; gravity at rest."""
    from lcmtypes import accelerometer_t
    from rosco.channels import ACCEL_BATCH, ACCEL_HZ

    batches: list[accelerometer_t] = []
    with Bus("bridge-test") as bus:
        bus.subscribe("gripper/right/accel", accelerometer_t, batches.append)
        assert Clock(bus).wait_for_sim(30), "no sim clock from the bridge"
        assert wait_for(lambda: len(batches) >= 30, 30)
    window = batches[1:]
    assert all(b.n == ACCEL_BATCH == len(b.samples) for b in window)
    assert all(b.sample_period_s == pytest.approx(1 / ACCEL_HZ) for b in window)
    # Samples fall on physics steps (240 Hz): each message within one step of its nominal time.
    stamps = np.array([b.header.utime for b in window]) / 1e6
    assert np.diff(stamps) == pytest.approx(np.full(len(stamps) - 1, ACCEL_BATCH / ACCEL_HZ), abs=1 / 240 + 1e-6)
    assert (len(window) - 1) * ACCEL_BATCH / (stamps[-1] - stamps[0]) == pytest.approx(ACCEL_HZ, rel=0.03)
    magnitudes = np.linalg.norm(np.concatenate([b.samples for b in window]), axis=1)
    assert np.median(magnitudes) == pytest.approx(9.81, abs=0.3)
