"""The frame tree: lookups across the tree, at past times, with clear errors; robot links live."""
from __future__ import annotations

import math
import subprocess
import sys
import threading
from typing import Iterator

import numpy as np
import pybullet as p
import pytest
from lcmtypes import joint_state_t
from scipy.spatial.transform import Rotation

from rosco.bus import Bus
from rosco.clock import Clock
from rosco.frames import (FrameError, StaleFrameError, Transform, TransformBuffer, publish_transforms,
                          transform_msg)
from sim_bridge import robot
from tests.support import wait_for


@pytest.fixture
def bus() -> Iterator[Bus]:
    with Bus("frames-test") as b:
        yield b


def rotz(deg: float) -> Rotation:
    return Rotation.from_euler("z", deg, degrees=True)


def test_lookup_composes_through_the_common_ancestor(bus):
    clock = Clock(bus, "wall")
    buffer = TransformBuffer(bus, clock)
    now = clock.now()
    buffer.add("map", "odom", now, Transform(np.array([1.0, 0, 0]), rotz(90)))
    buffer.add("odom", "base", now, Transform(np.array([0, 2.0, 0]), Rotation.identity()))
    buffer.add("map", "tag_3", now, Transform(np.array([0, 0, 1.0]), Rotation.identity()), is_static=True)
    base_in_map = buffer.lookup("map", "base")
    assert np.allclose(base_in_map.translation, [-1.0, 0.0, 0.0])
    tag_in_base = buffer.lookup("base", "tag_3")
    assert np.allclose((base_in_map * tag_in_base).translation, [0, 0, 1.0])
    assert np.allclose((buffer.lookup("tag_3", "base") * tag_in_base).matrix(), np.eye(4))


def test_lookup_at_a_past_time_interpolates(bus):
    clock = Clock(bus, "wall")
    buffer = TransformBuffer(bus, clock)
    now = clock.now()
    buffer.add("odom", "base", now - 1.0, Transform(np.array([0.0, 0, 0]), rotz(0)))
    buffer.add("odom", "base", now, Transform(np.array([1.0, 0, 0]), rotz(90)))
    halfway = buffer.lookup("odom", "base", now - 0.5)
    assert np.allclose(halfway.translation, [0.5, 0, 0])
    assert math.degrees(halfway.rotation.as_euler("xyz")[2]) == pytest.approx(45.0)


def test_without_hold_a_time_after_the_newest_stamp_waits_for_the_edge_that_brackets_it(bus):
    clock = Clock(bus, "wall")
    buffer = TransformBuffer(bus, clock)
    now = clock.now()
    buffer.add("odom", "base", now - 0.4, Transform(np.array([0.0, 0, 0]), rotz(0)))
    assert np.allclose(buffer.lookup("odom", "base", now - 0.2).translation, 0.0)         # held
    with pytest.raises(StaleFrameError, match="odom -> base at t=.* yet"):
        buffer.lookup("odom", "base", now - 0.2, hold=False)
    later = threading.Timer(0.2, lambda: buffer.add("odom", "base", now, Transform(np.array([1.0, 0, 0]), rotz(90))))
    later.start()
    between = buffer.lookup("odom", "base", now - 0.2, wait_s=5.0, hold=False)
    later.join()
    assert np.allclose(between.translation, [0.5, 0, 0])
    assert math.degrees(between.rotation.as_euler("xyz")[2]) == pytest.approx(45.0)


def test_a_clock_that_jumps_back_starts_the_edge_anew(bus):
    """Regression: the base published map -> odom stamped with wall time before it heard the sim
    clock; every later (sim-stamped) correction was then dropped as out of order, and goals in a
    task frame were resolved onto the map with the first correction for a whole run: the robot
    drove into a doorway, its goal 1.2 m off, once odometry had drifted that far."""
    clock = Clock(bus, "wall")
    buffer = TransformBuffer(bus, clock, history_s=1e10)
    buffer.add("map", "odom", 1.77e9, Transform(np.array([2.5, 2.0, 0.0]), rotz(0)))
    buffer.add("map", "odom", 60.0, Transform(np.array([2.4, 1.9, 0.0]), rotz(-3)))
    buffer.add("map", "odom", 59.9, Transform(np.array([9.0, 9.0, 0.0]), rotz(0)))     # late: dropped
    buffer.add("map", "odom", 60.1, Transform(np.array([2.3, 1.8, 0.0]), rotz(-4)))
    assert np.allclose(buffer.lookup("map", "odom", 60.05).translation, [2.35, 1.85, 0.0])
    assert buffer.frames()["odom"][1] == 60.1


def test_a_stale_edge_is_waited_for_when_asked_but_never_on_the_handler_thread(bus):
    """Regression: under load robot_state's odom edge lagged 1.1 s and look_at was rejected."""
    clock = Clock(bus, "wall")
    buffer = TransformBuffer(bus, clock, max_age_s=0.2)
    buffer.add("odom", "base", clock.now() - 1.0, Transform.identity())
    with pytest.raises(StaleFrameError, match="odom -> base is stale"):
        buffer.lookup("odom", "base")
    fresh = threading.Timer(0.3, lambda: buffer.add("odom", "base", clock.now(), Transform.identity()))
    fresh.start()
    assert np.allclose(buffer.lookup("odom", "base", wait_s=5.0).translation, 0.0)
    fresh.join()
    # A frame not heard of yet (just published elsewhere) is waited for too: regression of a
    # handoff whose look_at was refused "unknown frame 'task_frame'" as the executive bound it.
    late = threading.Timer(0.3, lambda: buffer.add("odom", "task", clock.now(), Transform.identity()))
    late.start()
    assert np.allclose(buffer.lookup("odom", "task", wait_s=5.0).translation, 0.0)
    late.join()
    buffer.add("odom", "base2", clock.now() - 1.0, Transform.identity())
    on_handler: list[BaseException] = []

    def look_up_in_a_handler(_msg: object) -> None:
        try:
            buffer.lookup("odom", "base2", wait_s=5.0)
        except StaleFrameError as err:
            on_handler.append(err)

    bus.subscribe("stale-test", joint_state_t, look_up_in_a_handler)
    bus.publish("stale-test", joint_state_t())
    assert wait_for(lambda: on_handler, 2.0)   # raised at once: waiting there would block delivery


def test_errors_name_the_frame_and_the_reason(bus):
    clock = Clock(bus, "wall")
    buffer = TransformBuffer(bus, clock, max_age_s=0.5)
    now = clock.now()
    buffer.add("odom", "base_footprint", now - 2.0, Transform.identity())
    buffer.add("map", "frozen_handle", now - 100.0, Transform.identity(), is_static=True)
    buffer.add("world", "island", now, Transform.identity())
    with pytest.raises(FrameError, match="unknown frame 'base_footprnt'; did you mean 'base_footprint'"):
        buffer.lookup("odom", "base_footprnt")
    with pytest.raises(FrameError, match="odom -> base_footprint is stale"):
        buffer.lookup("odom", "base_footprint")
    assert buffer.lookup("map", "frozen_handle") is not None  # named frames keep their last pose
    with pytest.raises(FrameError, match="not connected"):
        buffer.lookup("map", "island")


def test_transforms_travel_over_lcm(bus):
    clock = Clock(bus, "wall")
    buffer = TransformBuffer(bus, clock)
    with Bus("frames-publisher") as other:
        t = Transform(np.array([0.1, 0.2, 0.3]), rotz(30))
        assert wait_for(lambda: publish_transforms(other, [transform_msg("a", "b", clock.now_utime(), t)])
                        or buffer.can_transform("a", "b"), 5)
    got = buffer.lookup("a", "b")
    assert np.allclose(got.translation, [0.1, 0.2, 0.3]) and np.allclose(got.quat, t.quat)


def test_robot_state_publishes_links_that_match_pybullet(processes):
    processes.python("-m", "sim_bridge", "--rtf", "1.0")
    processes.python("-m", "services.robot_state")
    states: list[joint_state_t] = []
    with Bus("frames-check") as bus:
        clock = Clock(bus)
        buffer = TransformBuffer(bus, clock)
        bus.subscribe("joint_states", joint_state_t, states.append)
        assert buffer.wait_for("base_footprint", "l_gripper_tool_frame", 30)
        assert buffer.wait_for("odom", "base_footprint", 10)
        # Independent forward kinematics: PyBullet on the same URDF at the same joint angles.
        client = p.connect(p.DIRECT)
        try:
            pr2 = robot.load_pr2(client, fixed_base=True)
            msg = states[-1]
            tool = buffer.lookup("base_footprint", "l_gripper_tool_frame", msg.header.utime / 1e6)
            for name, q in zip(msg.name, msg.position):
                if name in pr2.joint_index:
                    p.resetJointState(pr2.body_id, pr2.joint_index[name], q, physicsClientId=client)
            xyz = p.getLinkState(pr2.body_id, pr2.link_index["l_gripper_tool_frame"],
                                 computeForwardKinematics=True, physicsClientId=client)[4]
        finally:
            p.disconnect(client)
        assert np.linalg.norm(tool.translation - np.array(xyz)) < 1e-3
    printed = subprocess.run([sys.executable, "-m", "rosco.cli", "frames", "--listen", "1.5"],
                             capture_output=True, text=True, timeout=30)
    assert printed.returncode == 0, printed.stderr
    assert "odom" in printed.stdout and "  base_footprint" in printed.stdout
    assert "l_gripper_tool_frame" in printed.stdout and "(static)" in printed.stdout
