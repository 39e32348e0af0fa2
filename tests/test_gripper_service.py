"""The gripper service against the real sim bridge: motions, holding, contact, bump, slip, run-stop.

Scenes are test-only homes written per test: the right hand is driven to REACH (forward,
horizontal, fingers closing sideways) and the object, surface or wall is placed where PyBullet
forward kinematics of REACH puts the hand. The bridge servos settle on the commanded angles,
so the object really is between the fingers.
"""
from __future__ import annotations

import math
import subprocess
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

import numpy as np
import pybullet as p
import pytest
import yaml

from lcmtypes import gripper_event_t, gripper_signals_t, joint_command_t, joint_state_t, run_stop_t
from pr2_description import ARM_JOINTS, TOOL_FRAMES, TUCK_PRESETS
from rosco.actions import GoalStatus
from rosco.bus import Bus
from rosco.clock import Clock
from services.gripper.client import Gripper
from services.gripper.detect import (
    BUMP,
    CONTACT,
    DEFAULT_BUMP_MPS2,
    DEFAULT_CONTACT_N,
    DEFAULT_SLIP,
    FINGERS,
    SLIP,
    BumpDetector,
    EdgeTrigger,
    Reading,
    TactileDetector,
)
from sim_bridge import robot
from tests.support import wait_for

SIDE = "right"
ARM = ARM_JOINTS[SIDE]
REACH = [-0.3, 0.5, 0.0, -0.3, 0.0, -0.2, 0.0]   # hand forward at 0.54 m, level, gap axis horizontal
ABOVE = [-0.3, 0.2, 0.0, -0.3, 0.0, -0.2, 0.0]   # the same arm 0.27 m higher: approach from above
ROBOT_AT = (2.5, 2.0)
RTF = "2"
FINGERTIP_HALF_HEIGHT_M = 0.011
BLOCK_WIDTH_M, BLOCK_HEIGHT_M = 0.05, 0.08
SURFACE_BELOW_M = 0.03        # the guarded reach's table top, below the fingertips
WALL_CLEARANCE_M = 0.06       # the bump wall, beside the right fingertip


# ---- scenes ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Hand:
    """The right tool frame at REACH: position, and the gripper's x (forward) and y (gap) axes."""

    xyz: np.ndarray
    x_axis: np.ndarray
    y_axis: np.ndarray

    @property
    def yaw_deg(self) -> float:
        return math.degrees(math.atan2(self.x_axis[1], self.x_axis[0]))

    def at(self, forward: float = 0.0, left: float = 0.0) -> list[float]:
        return [float(v) for v in self.xyz + forward * self.x_axis + left * self.y_axis]


def hand_at_reach() -> Hand:
    client = p.connect(p.DIRECT)
    try:
        pr2 = robot.load_pr2(client, (*ROBOT_AT, 0.0), 0.0, fixed_base=True)
        pr2.reset_joints(TUCK_PRESETS["l_arm_tucked"])
        pr2.reset_joints(dict(zip(ARM, REACH)))
        xyz, quat = p.getLinkState(pr2.body_id, pr2.link_index[TOOL_FRAMES[SIDE]],
                                   physicsClientId=client)[4:6]
        rotation = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
    finally:
        p.disconnect(client)
    return Hand(np.array(xyz), rotation[:, 0], rotation[:, 1])


def write_home(folder: Path, mechanisms: list[dict] = (), walls: list[dict] = ()) -> Path:
    home = {"format": 1, "name": "gripper_test", "floor": {"size": [9.0, 8.0], "center": [4.5, 4.0]},
            "mechanisms": list(mechanisms), "walls": list(walls)}
    path = folder / "home.yaml"
    path.write_text(yaml.safe_dump(home))
    site = {"format": 1, "name": "gripper_test", "robot_start": {"default": {"xyz": [*ROBOT_AT, 0.0]}}}
    (folder / "site.yaml").write_text(yaml.safe_dump(site))
    return path


def block_scene(folder: Path, hand: Hand) -> Path:
    """A block between the open fingers at REACH, on a stand that stays clear of the palm."""
    stand_top = hand.xyz[2] - BLOCK_HEIGHT_M / 2 - 0.001
    x, y, _ = hand.at()
    return write_home(folder, [{
        "name": "stand", "kind": "table",
        "pose": {"xyz": [x, y, 0.0], "rpy_deg": [0, 0, hand.yaw_deg]},
        "params": {"size_m": [0.1, 0.1, float(stand_top)]},
        "attached": [{"name": "block", "kind": "graspable", "pose": {"xyz": [0.0, 0.0, float(stand_top)]},
                      "params": {"shape": "box", "width_m": BLOCK_WIDTH_M, "height_m": BLOCK_HEIGHT_M,
                                 "mass_kg": 0.2, "friction": 1.0}}],
    }])


def surface_scene(folder: Path, hand: Hand) -> Path:
    """A table top just under the fingertips (and not under the palm), for the guarded reach."""
    top = hand.xyz[2] - FINGERTIP_HALF_HEIGHT_M - SURFACE_BELOW_M
    x, y, _ = hand.at(forward=0.09)
    return write_home(folder, [{"name": "surface", "kind": "table",
                                "pose": {"xyz": [x, y, 0.0], "rpy_deg": [0, 0, hand.yaw_deg]},
                                "params": {"size_m": [0.18, 0.3, float(top)]}}])


def wall_scene(folder: Path, hand: Hand) -> Path:
    """A short wall to the right of the hand (the side a shoulder-pan swing moves it to)."""
    thickness = 0.1
    offset = 0.045 + 0.011 + WALL_CLEARANCE_M + thickness / 2   # open finger + fingertip + clearance
    start, end = hand.at(-0.15, -offset), hand.at(0.15, -offset)
    return write_home(folder, walls=[{"from": start[:2], "to": end[:2], "thickness": thickness}])


# ---- the process set ------------------------------------------------------------------------
@dataclass
class Robot:
    """The bridge and the gripper service as a test drives them, with what it heard."""

    bus: Bus
    clock: Clock
    gripper: Gripper
    joints: list[joint_state_t] = field(default_factory=list)
    events: list[gripper_event_t] = field(default_factory=list)
    signals: list[gripper_signals_t] = field(default_factory=list)

    def joint(self, name: str) -> float:
        last = self.joints[-1]
        return last.position[list(last.name).index(name)]

    def joint_at(self, name: str, stamp_s: float) -> float:
        """The joint's position in the first joint state at or after stamp_s."""
        state = next(s for s in self.joints if s.header.utime / 1e6 >= stamp_s)
        return state.position[list(state.name).index(name)]

    def command_arm(self, positions: list[float], names: list[str] = ARM,
                    velocities: list[float] | None = None, max_effort: float = 0.0) -> None:
        msg = joint_command_t()
        msg.n, msg.name, msg.position = len(names), list(names), list(positions)
        msg.velocity = list(velocities or [0.0] * len(names))
        msg.max_effort = [max_effort] * len(names)
        msg.header.utime = self.clock.now_utime()
        self.bus.publish("joint_command", msg)

    def move_arm(self, positions: list[float], duration: float = 0.0, timeout: float = 20.0) -> None:
        """Moves the arm there, at full speed or in a straight joint-space line of `duration`
        sim s (no overshoot), and commands it again every half second until it is there."""
        if duration > 0:  # step by step, so a late test process pauses the arm instead of jumping it
            start, steps, rate = [self.joint(n) for n in ARM], int(duration * 50), self.clock.rate(50.0)
            for k in range(1, steps + 1):
                self.command_arm([a + k / steps * (b - a) for a, b in zip(start, positions)],
                                 velocities=[(b - a) / duration for a, b in zip(start, positions)])
                rate.sleep()

        def there() -> bool:  # and at rest, not passing through
            last = self.joints[-1]
            index = [list(last.name).index(n) for n in ARM]
            error = max(abs(last.position[i] - q) for i, q in zip(index, positions))
            if error > 0.005:
                self.command_arm(positions)
            return error <= 0.005 and max(abs(last.velocity[i]) for i in index) < 0.01
        assert wait_for(there, timeout, poll=0.25), f"the arm did not reach {positions}"

    def run_stop(self, engaged: bool) -> None:
        msg = run_stop_t()
        msg.engaged, msg.source = engaged, "test"
        self.bus.publish("run_stop", msg)

    def baseline_ready(self) -> bool:
        return any(s.side == SIDE and s.baseline_ready for s in self.signals[-3:])


@pytest.fixture
def start_robot(processes) -> Iterator:
    """start_robot(home=None, rtf=RTF) runs the bridge (in that home) and the gripper service."""
    opened: list[Robot] = []

    def start(home: Path | None = None, rtf: str = RTF) -> Robot:
        bridge = ["-m", "sim_bridge", "--rtf", rtf, "--seed", "1"] + (["--home", str(home)] if home else [])
        processes.python(*bridge, stderr=subprocess.DEVNULL)
        processes.python("-m", "services.gripper", stderr=subprocess.DEVNULL)
        bus = Bus("gripper-test").start()
        clock = Clock(bus)
        bot = Robot(bus, clock, Gripper(bus, clock))
        bus.subscribe("joint_states", joint_state_t, bot.joints.append, queue_capacity=1000)
        bus.subscribe("gripper/events", gripper_event_t, bot.events.append, queue_capacity=1000)
        bus.subscribe(f"gripper/{SIDE}/signals", gripper_signals_t, bot.signals.append, queue_capacity=1000)
        assert clock.wait_for_sim(30), "no sim clock from the bridge"
        assert wait_for(bot.baseline_ready, 30), "the gripper service never learnt the fingertip baseline"
        opened.append(bot)
        return bot

    yield start
    for bot in opened:
        bot.gripper.shutdown()
        bot.bus.close()


# ---- tests against the processes ------------------------------------------------------------
def test_open_then_close_on_nothing(start_robot):
    bot = start_robot()
    opened = bot.gripper.open(SIDE)
    assert opened.succeeded, opened.text
    assert opened.gap == pytest.approx(0.09, abs=0.003) and not opened.holding
    closed = bot.gripper.close(SIDE)
    assert closed.succeeded, closed.text
    assert closed.gap == pytest.approx(0.0, abs=0.003) and not closed.holding
    too_wide = bot.gripper.move(SIDE, 0.2)
    assert too_wide.status is GoalStatus.REJECTED and "between 0 and 9 cm" in too_wide.text


def test_closing_on_an_object_holds_it_at_its_width_and_a_loosened_grip_slips(start_robot, tmp_path):
    bot = start_robot(block_scene(tmp_path, hand_at_reach()))
    assert bot.gripper.open(SIDE).succeeded
    bot.move_arm(ABOVE)
    bot.move_arm(REACH, duration=1.0)
    grasp = bot.gripper.close(SIDE, effort=40.0)
    assert grasp.succeeded, grasp.text
    assert grasp.holding, "closing on the block must report holding"
    assert grasp.gap == pytest.approx(BLOCK_WIDTH_M, abs=0.004)

    bot.move_arm(ABOVE, duration=1.0)  # lift the block off its stand
    assert not any(e.kind == SLIP for e in bot.events), "an ordinary lift is no slip"
    watch = bot.gripper.start_wait(SIDE, [SLIP], timeout_s=5.0)
    loosen = bot.gripper.move(SIDE, 0.0, effort=0.2)     # too weak to carry 0.2 kg: it drops
    assert loosen.succeeded, loosen.text
    assert watch.wait(15)
    slip = bot.gripper.event_outcome(watch)
    assert slip.detected and slip.kind == SLIP, slip.text
    assert slip.magnitude >= DEFAULT_SLIP
    assert wait_for(lambda: bot.joint("r_gripper_joint") < 0.01, 5), "the block should have dropped out"
    assert any(e.kind == SLIP and e.side == SIDE for e in bot.events)


def test_a_guarded_reach_stops_at_contact_and_a_higher_threshold_does_not_fire(start_robot, tmp_path):
    bot = start_robot(surface_scene(tmp_path, hand_at_reach()))
    bot.move_arm(ABOVE)
    bot.move_arm(REACH, duration=1.0)
    heavy_touch_n = 20.0       # the compliant reach presses at most ~10 N
    first_event = len(bot.events)
    light = bot.gripper.start_wait(SIDE, [CONTACT], timeout_s=10.0)
    heavy = bot.gripper.start_wait(SIDE, [CONTACT], {CONTACT: heavy_touch_n}, timeout_s=6.0)
    # Lower the hand slowly and compliantly (shoulder lift at 0.02 rad/s, ~1.8 cm/s, with at
    # most 5 N m) until the wait ends.
    lift, speed, rate = REACH[1], 0.02, bot.clock.rate(50.0)
    while not light.is_done and lift < REACH[1] + 0.15:
        lift += speed / 50.0
        bot.command_arm([lift], ["r_shoulder_lift_joint"], [speed], max_effort=5.0)
        rate.sleep()
    touch = bot.gripper.event_outcome(light)
    assert touch.detected and touch.kind == CONTACT, touch.text
    assert touch.magnitude >= DEFAULT_CONTACT_N and touch.finger in FINGERS
    at_touch = bot.joint_at("r_shoulder_lift_joint", touch.stamp)
    expected = REACH[1] + SURFACE_BELOW_M / 0.9            # ~0.9 m from shoulder to fingertips
    assert at_touch == pytest.approx(expected, abs=0.02), "contact should fire as the fingertips touch"
    bot.clock.sleep(0.5)
    assert bot.joint("r_shoulder_lift_joint") - at_touch < 0.01, "the reach should have stopped"
    assert heavy.wait(15) and heavy.status is GoalStatus.ABORTED and "timed out" in heavy.text, \
        f"{bot.gripper.event_outcome(heavy)} (the light touch at {touch.stamp})"
    peak = max(max(s.contact_force) for s in bot.signals if s.header.utime / 1e6 >= touch.stamp - 0.1)
    assert DEFAULT_CONTACT_N <= peak < heavy_touch_n, f"peak fingertip force {peak:.2f} N"
    contacts = [e for e in bot.events[first_event:] if e.kind == CONTACT and e.side == SIDE]
    assert contacts and contacts[0].magnitude >= DEFAULT_CONTACT_N
    assert abs(contacts[0].header.utime / 1e6 - touch.stamp) < 0.1


def test_a_bump_is_detected_when_the_gripper_taps_a_wall(start_robot, tmp_path):
    hand = hand_at_reach()
    bot = start_robot(wall_scene(tmp_path, hand))
    assert bot.gripper.open(SIDE).succeeded
    bot.move_arm(ABOVE)
    bot.move_arm(REACH, duration=1.0)
    first_event = len(bot.events)
    watch = bot.gripper.start_wait(SIDE, [BUMP], timeout_s=5.0)
    bot.command_arm([REACH[0] - 0.6], ["r_shoulder_pan_joint"])   # swing right, at full speed
    assert watch.wait(15)
    bump = bot.gripper.event_outcome(watch)
    assert bump.detected and bump.kind == BUMP, bump.text
    assert bump.magnitude >= DEFAULT_BUMP_MPS2
    # It is the impact, not the start of the swing: the hand had crossed the clearance.
    radius = np.linalg.norm(hand.xyz[:2] - np.array(ROBOT_AT))
    swung = REACH[0] - bot.joint_at("r_shoulder_pan_joint", bump.stamp)
    assert swung >= 0.8 * WALL_CLEARANCE_M / radius, f"bump after only {swung:.3f} rad of swing"
    assert bot.joint("r_shoulder_pan_joint") > REACH[0] - 0.3, "the wall should have stopped the swing"
    bumps = [e for e in bot.events[first_event:] if e.kind == BUMP]
    assert bumps and all(REACH[0] - bot.joint_at("r_shoulder_pan_joint", e.header.utime / 1e6)
                         >= 0.8 * WALL_CLEARANCE_M / radius for e in bumps), "a bump during the free swing"


def test_cancel_holds_the_gap_and_run_stop_aborts_an_active_goal(start_robot):
    bot = start_robot(rtf="1")   # a full close takes 0.45 s: cancel or stop well within it
    assert bot.gripper.open(SIDE).succeeded
    closing = bot.gripper.start_move(SIDE, 0.0)
    assert wait_for(lambda: bot.joint("r_gripper_joint") < 0.07, 10, poll=0.002), "the gripper never moved"
    closing.cancel()
    assert closing.wait(10) and closing.status is GoalStatus.PREEMPTED, closing.text
    bot.clock.sleep(0.2)
    held = bot.joint("r_gripper_joint")
    assert 0.005 < held < 0.07
    bot.clock.sleep(0.5)
    assert bot.joint("r_gripper_joint") == pytest.approx(held, abs=0.002), "cancel should hold the gap"

    assert bot.gripper.open(SIDE).succeeded
    closing = bot.gripper.start_move(SIDE, 0.0)
    assert wait_for(lambda: bot.joint("r_gripper_joint") < 0.085, 10, poll=0.002), "the gripper never moved"
    bot.run_stop(True)
    assert closing.wait(10) and closing.status is GoalStatus.ABORTED, closing.text
    assert "run-stop" in closing.text and closing.result.gap > 0.01
    refused = bot.gripper.move(SIDE, 0.0)
    assert refused.status is GoalStatus.REJECTED and "run-stop" in refused.text
    bot.run_stop(False)
    assert wait_for(lambda: bot.gripper.move(SIDE, 0.0).succeeded, 10)


# ---- the detectors alone --------------------------------------------------------------------
def _cells(rng: np.random.Generator, offsets: np.ndarray, load: np.ndarray | None = None) -> np.ndarray:
    cells = offsets + rng.normal(0.0, 0.02, offsets.shape)
    return cells if load is None else cells + load


def test_contact_is_force_above_each_cells_learnt_baseline():
    rng = np.random.default_rng(0)
    offsets = rng.uniform(0.0, 0.3, (2, 22))
    detector = TactileDetector()
    quiet = [detector.update(k / 25, _cells(rng, offsets), False) for k in range(50)]
    assert quiet[-1].baseline_ready and max(max(r.contact_force) for r in quiet[20:]) < DEFAULT_CONTACT_N
    load = np.zeros((2, 22))
    load[1, 10:13] = 0.3                           # 0.9 N on the right fingertip's pad
    touched = detector.update(2.0, _cells(rng, offsets, load), False)
    assert touched.contact_force[1] == pytest.approx(0.9, abs=0.15)
    contact = next(r for r in touched.readings if r.kind == CONTACT)
    assert contact.finger == "right_finger" and contact.magnitude >= DEFAULT_CONTACT_N


def test_a_baseline_learnt_in_contact_recovers_once_released():
    rng = np.random.default_rng(1)
    offsets = rng.uniform(0.0, 0.3, (2, 22))
    pressed = np.zeros((2, 22))
    pressed[0, 8] = 2.0
    detector = TactileDetector()
    for k in range(15):                            # the service started while something touched
        detector.update(k / 25, _cells(rng, offsets, pressed), False)
    later = [detector.update(1 + k / 25, _cells(rng, offsets), False) for k in range(40)]
    assert abs(later[-1].contact_force[0]) < 0.2


def test_slip_is_grip_force_lost_while_holding_and_not_when_releasing():
    rng = np.random.default_rng(2)
    offsets = rng.uniform(0.0, 0.3, (2, 22))
    grip = np.zeros((2, 22))
    grip[:, 14:17] = 10.0
    for releasing, expected in ((False, 1.0), (True, 0.0)):
        detector = TactileDetector()
        for k in range(20):
            detector.update(k / 25, _cells(rng, offsets), False)
        holding = [detector.update(1 + k / 25, _cells(rng, offsets, grip), True) for k in range(10)]
        assert holding[-1].holding and holding[-1].slip < 0.05
        after = [detector.update(1.4 + k / 25, _cells(rng, offsets), False, releasing) for k in range(8)]
        assert max(r.slip for r in after) == pytest.approx(expected, abs=0.05)


def test_bump_ignores_gravity_and_slow_turns_but_not_a_spike():
    detector = BumpDetector()
    readings = []
    for k in range(200):                            # the palm turning at 0.5 rad/s
        angle = 0.5 * k / 100
        gravity = 9.81 * np.array([math.sin(angle), 0.0, math.cos(angle)])
        readings.append(detector.update(k / 100, gravity).magnitude)
    assert max(readings[5:]) < 1.0
    spike = detector.update(2.0, gravity + np.array([0.0, 40.0, 0.0]))
    assert spike.magnitude > DEFAULT_BUMP_MPS2


def test_the_event_stream_fires_once_per_crossing():
    contact = EdgeTrigger(CONTACT, 0.5)
    forces = [0.0, 0.6, 0.9, 0.4, 0.7, 0.1, 0.8]   # dips to 0.4 do not re-arm; 0.1 does
    fired = [contact.update(Reading(k * 0.04, CONTACT, f)) for k, f in enumerate(forces)]
    assert fired == [False, True, False, False, False, False, True]
    bump = EdgeTrigger(BUMP, 10.0)
    times_and_levels = [(0.0, 20.0), (0.01, 30.0), (0.1, 0.0), (0.2, 25.0), (0.6, 0.0), (0.7, 25.0)]
    fired = [bump.update(Reading(t, BUMP, level)) for t, level in times_and_levels]
    assert fired == [True, False, False, False, False, True]
