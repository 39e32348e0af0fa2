"""Contact motions of the arm service on the home's mechanisms, in a real launched set.

sim_bridge starts the robot at `bedroom_drawers_reach` (the top drawer's bar handle in front of
the right shoulder), with robot_state and services.arm. The test opens the drawer itself (grasp
the bar, pull) and checks the drawer through the evaluation-only ground truth; where the
mechanism is comes from the home built in this process (the same file the bridge loads).
"""
from __future__ import annotations

import json
import math
import subprocess
from dataclasses import dataclass
from typing import Iterator

import numpy as np
import pinocchio as pin
import pybullet as p
import pytest

from lcmtypes import gripper_command_t, gripper_state_t, ground_truth_t, joint_state_t
from pr2_description import READY_PRESETS, TOOL_FRAMES
from rosco.actions import GoalStatus
from rosco.bus import Bus
from rosco.clock import Clock
from rosco.frames import Transform
from services.arm.client import ArmClient
from services.robot_state import RobotModel
from sim_bridge.mechanisms.chest_of_drawers import FRONT_M
from tests.support import Processes, free_udpm_url, wait_for

CHEST, DRAWER = "bedroom_drawers", "top"
# The right gripper pointing forward at shoulder height (the mirror of tests/test_arm_service.py's
# READY_LEFT), and rolled a quarter turn so its fingers close above and below a horizontal bar.
READY_RIGHT = READY_PRESETS["r_arm_ready"]
FINGERS_VERTICAL = (-math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5))    # roll -90 deg in base_footprint
PULL_M = 0.15
# Let go and back off this far: the bar (7 mm radius) clear of the fingertips (the arm reaches
# 4 cm nearer the body from there, this close to the chest).
BACK_OFF_M = 0.06
# Closed, the fingertips reach this far ahead of the tool frame (measured: the drawer starts to
# move when the tool frame is 1.9 cm short of its front).
FIST_REACH_M = 0.02
PUSH_ABOVE_BAR_M = 0.06     # the fist pushes the drawer front above its bar handle


@dataclass
class Chest:
    """World positions of the top drawer's bar and front face with the drawer shut."""

    bar: np.ndarray
    front: np.ndarray


def _chest() -> Chest:
    from sim_bridge.world import Home
    client = p.connect(p.DIRECT)
    try:
        chest = Home(client, "default").mechanisms[CHEST]
        link = p.getLinkState(chest.body, chest.joints[DRAWER], physicsClientId=client)
        at = [np.array(p.multiplyTransforms(link[4], link[5], local, (0, 0, 0, 1), physicsClientId=client)[0])
              for local in (chest.handles[DRAWER], (FRONT_M, 0.0, 0.0))]
        return Chest(*at)
    finally:
        p.disconnect(client)


@dataclass
class Robot:
    bus: Bus
    clock: Clock
    arm: ArmClient
    truth: list[ground_truth_t]
    states: list[joint_state_t]
    gripper: list[gripper_state_t]

    def extension(self) -> float:
        """The drawer's true extension (m), from a ground truth stamped after now."""
        now = self.clock.now()
        assert wait_for(lambda: self.truth[-1].header.utime / 1e6 > now, 10), "no fresh ground truth"
        entries = {m.name: m.state_json for m in self.truth[-1].mechanisms}
        return float(json.loads(entries[CHEST])[DRAWER])

    def in_base(self, world_xyz: np.ndarray) -> np.ndarray:
        pose = self.truth[-1].robot_pose
        return Transform.from_xyz_quat(pose.position, pose.orientation).inverse().apply(world_xyz)

    def tool(self) -> np.ndarray:
        """The right tool frame in base_footprint, by forward kinematics of the newest joint states."""
        model = RobotModel()
        model.set_positions(list(self.states[-1].name), list(self.states[-1].position))
        pin.framesForwardKinematics(model.model, model.data, model.q)
        placement = model.data.oMf[model.model.getFrameId("base_footprint")].actInv(
            model.data.oMf[model.model.getFrameId(TOOL_FRAMES["right"])])
        return placement.translation.copy()

    def grip(self, gap: float, effort: float = 60.0) -> None:
        """Commands the right gripper directly (no gripper service in this set) and waits until it
        is there or holds something."""
        msg = gripper_command_t()
        msg.header.utime = self.clock.now_utime()
        msg.side, msg.gap, msg.max_effort = "right", gap, effort
        self.bus.publish("gripper/command", msg)
        since = self.clock.now()
        assert self.clock.wait_until(lambda: self.gripper and self.gripper[-1].header.utime / 1e6 > since + 0.3
                                     and (abs(self.gripper[-1].gap - gap) < 0.003 or self.gripper[-1].stalled),
                                     20, poll=0.05), f"the gripper did not get to {gap} m"

    def line(self, xyz: np.ndarray, speed: float = 0.1):
        return self.arm.line_to("right", tuple(float(v) for v in xyz), FINGERS_VERTICAL,
                                linear_speed=speed, timeout=90)


@pytest.fixture(scope="module")
def pr2(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Robot]:
    url = free_udpm_url()  # one port for the whole module
    env = {"LCM_DEFAULT_URL": url, "ROSCO_HOME": str(tmp_path_factory.mktemp("rosco_home"))}
    procs = Processes()
    try:
        procs.python("-m", "sim_bridge", "--rtf", "2", "--start-pose", "bedroom_drawers_reach", env=env,
                     stderr=subprocess.DEVNULL)
        procs.python("-m", "services.robot_state", env=env)
        procs.python("-m", "services.arm", env=env)
        with Bus("contact-test", url) as bus:
            clock = Clock(bus)
            pr2 = Robot(bus, clock, ArmClient(bus, clock, server_timeout=60, lost_timeout=5.0), [], [], [])
            bus.subscribe("sim/ground_truth", ground_truth_t, pr2.truth.append)
            bus.subscribe("joint_states", joint_state_t, pr2.states.append)
            bus.subscribe("gripper/right/state", gripper_state_t, pr2.gripper.append)
            assert clock.wait_for_sim(60), "no sim clock"
            assert wait_for(lambda: pr2.truth and pr2.states, 30), "no ground truth or joint states"
            yield pr2
            pr2.arm.close()
    finally:
        procs.stop_all()


def test_position_priority_pushes_an_open_drawer_shut(pr2: Robot):
    chest = _chest()
    bar, front = pr2.in_base(chest.bar), pr2.in_base(chest.front)
    assert pr2.extension() < 0.002
    # Open it: the right gripper round the bar, pull 15 cm straight back, let go, back off.
    untuck = pr2.arm.tuck(True, False, timeout=90)
    assert untuck.status is GoalStatus.SUCCEEDED, untuck.text
    ready = pr2.arm.move_joints([(2.5, READY_RIGHT)], timeout=60)
    assert ready.status is GoalStatus.SUCCEEDED, ready.text
    pr2.grip(0.08)
    for target in (bar - (0.12, 0, 0), bar):
        reach = pr2.line(target)
        assert reach.status is GoalStatus.SUCCEEDED, reach.text
    pr2.grip(0.0)
    pull = pr2.line(bar - (PULL_M, 0, 0), speed=0.08)
    assert pull.status is GoalStatus.SUCCEEDED, pull.text
    opened = pr2.extension()
    assert opened > PULL_M - 0.03, f"the drawer opened only {opened * 100:.1f} cm"
    pr2.grip(0.08)
    off = pr2.line(pr2.tool() - (BACK_OFF_M, 0, 0))
    assert off.status is GoalStatus.SUCCEEDED, off.text
    fist = pr2.tool() + (0.0, 0.0, PUSH_ABOVE_BAR_M)
    lift = pr2.line(fist)
    assert lift.status is GoalStatus.SUCCEEDED, lift.text
    pr2.grip(0.0)
    # The motion under test: one straight line to where the fist meets the shut drawer's front.
    goal = np.array([front[0] - FIST_REACH_M, fist[1], fist[2]])
    push = pr2.line(goal, speed=0.05)
    assert push.status is GoalStatus.SUCCEEDED, push.text
    shut = pr2.extension()
    print(f"drawer opened {opened * 100:.1f} cm; pushed shut to {shut * 1000:.1f} mm in {push.result.duration:.1f} s "
          f"(nominal {push.result.nominal_duration:.1f} s), line error {push.result.max_line_error * 1000:.1f} mm")
    assert shut < 0.01
