"""The shipped behaviors: all valid, and each runs to `succeeded` in a launched default set.

Each end-to-end test is what a user does: park the robot where it sees the deployment's tag
(ROSCO_START_POSE, read by the simulator and the base alike), then `rosco run --deployment NAME
--launch default`. The physical effect is checked on the simulator's ground truth, which only
tests read, and the arm's motion on the simulator's own joint states.

The long scenarios (`make test-long`) run them one after the other in one launched set,
parking the robot from deployment to deployment: what the single runs, each on a fresh robot,
cannot show is whether a behavior still works after another left the robot and world changed.
"""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import psutil
import pytest
import yaml

from executive.behavior import load_behavior
from homes import site
from lcmtypes import ground_truth_t, joint_state_t
from pr2_description import ARM_JOINTS, TUCK_PRESETS
from rosco.bus import Bus
from rosco.launch.handle import launched
from rosco.paths import rosco_home

REPO = Path(__file__).resolve().parents[1]
SHIPPED = sorted((REPO / "behaviors").rglob("*.yaml"))
RUN_TIMEOUT_S = 420
WAVE = REPO / "behaviors" / "wave_hello.yaml"
# Every joint within 5 deg of each key frame: the arm came within 0-1.4 deg of them, 2.9 deg
# with the machine overloaded (a second simulator running); a wave of half the size (15 deg
# short at every turn) or no wave fails.
WAVE_TOLERANCE = math.radians(5.0)
TOUR_TIMEOUT_S = 1800
LAUNCHER_STOP_S = 20.0
PARK_TOLERANCE_M, PARK_TOLERANCE_DEG = 0.10, 5.0
# A calibrated head camera. The shipped deployments' offsets were set with an exact camera; with
# the simulator's default camera errors (about 1 cm at a device, docs/sim_bridge.md) the
# behaviors that act at the deployment's point missed on seed 0 (2026-12-20): light_switch the
# 0.8 cm lever, rocker_switch the rocker. A user re-adjusts a deployment on their robot
# (`rosco deploy adjust`), or lets the learner find where it works (tests/test_learning_e2e.py,
# which runs with the errors on).
CALIBRATED = {"ROSCO_CAMERA_ERRORS": "0"}


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: str(p.relative_to(REPO)))
def test_every_shipped_behavior_validates(path: Path):
    assert load_behavior(path).walk()


class Truth:
    """Every ground-truth message of the run (or of a part of it), decoded."""

    def __init__(self, messages: list[ground_truth_t] | None = None) -> None:
        self.messages: list[ground_truth_t] = [] if messages is None else messages

    def mechanisms(self, msg: ground_truth_t) -> dict[str, dict]:
        return {m.name: json.loads(m.state_json) for m in msg.mechanisms}

    @property
    def first(self) -> ground_truth_t:
        return self.messages[0]

    @property
    def last(self) -> ground_truth_t:
        return self.messages[-1]

    def series(self, mechanism: str) -> list[dict]:
        return [self.mechanisms(m)[mechanism] for m in self.messages]

    def held(self, side: str = "right") -> list[str]:
        return [json.loads(m.held_json)[side] for m in self.messages]


class Joints:
    """The true angles of `names` over the run, in sim time: the simulator's joint_states are
    PyBullet's own joint positions, unfiltered."""

    def __init__(self, names: list[str]) -> None:
        self.names = names
        self.times: list[float] = []
        self.positions: list[list[float]] = []

    def on_state(self, msg: joint_state_t) -> None:
        index = {name: i for i, name in enumerate(msg.name)}
        self.times.append(msg.header.utime / 1e6)
        self.positions.append([msg.position[index[name]] for name in self.names])


def rosco_run(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    """`rosco run ARGS`, failing after RUN_TIMEOUT_S. A set it launched is stopped first then:
    the launcher has a session of its own and would outlive a killed `rosco run`, loading the
    machine for every test after."""
    # As fast as the set goes (issue 12: long runs at --rtf max); ROSCO_RTF=1 runs them at real time.
    proc = subprocess.Popen([sys.executable, "-m", "rosco.cli", "run", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=REPO,
                            env={"ROSCO_RTF": "max", **CALIBRATED, **os.environ, **(env or {})})
    try:
        out, err = proc.communicate(timeout=RUN_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        launchers = psutil.Process(proc.pid).children()
        for launcher in launchers:
            launcher.send_signal(signal.SIGINT)
        for launcher in psutil.wait_procs(launchers, timeout=LAUNCHER_STOP_S)[1]:
            launcher.kill()                 # its children follow it (PDEATHSIG)
        proc.kill()
        out, err = proc.communicate()
        pytest.fail(f"rosco run {' '.join(args)}: no outcome within {RUN_TIMEOUT_S} s\n{out[-4000:]}{err[-3000:]}")
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


def run_launched(*args: str, env: dict[str, str] | None = None,
                 joints: Joints | None = None) -> tuple[subprocess.CompletedProcess, Truth, float]:
    """`rosco run ARGS --launch default` with `env`, hearing the ground truth (and `joints`) all along."""
    truth = Truth()
    with Bus("shipped-behavior-test") as bus:
        bus.subscribe("sim/ground_truth", ground_truth_t, truth.messages.append)
        if joints is not None:
            bus.subscribe("joint_states", joint_state_t, joints.on_state)
        started = time.monotonic()
        done = rosco_run(*args, "--launch", "default", env=env)
        took = time.monotonic() - started
    assert truth.messages, "no ground truth heard from the launched simulator"
    print(f"{' '.join(args)}: {took:.0f} s (sim {truth.last.header.utime / 1e6:.0f} s)")
    return done, truth, took


def assert_succeeded(done: subprocess.CompletedProcess, behavior: str) -> None:
    assert done.returncode == 0 and f"{behavior}: succeeded" in done.stdout, \
        done.stdout[-4000:] + done.stderr[-3000:]


def wave_key_frames() -> np.ndarray:
    """The right arm's key frames of wave_hello's `wave` state (K, 7), in rad."""
    frames = yaml.safe_load(WAVE.read_text())["states"]["wave"]["params"]["key_frames"]
    return np.radians([frame["right"] for frame in frames])


def angle_errors(positions: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """|positions - targets| wrapped to [0, pi]: the forearm and wrist roll are continuous."""
    return np.abs(np.angle(np.exp(1j * (positions - targets))))


def reached_in_order(joints: Joints, key_frames: np.ndarray, tolerance: float) -> list[tuple[float, np.ndarray]]:
    """(sim time, closest per-joint |error|) of each key frame in turn, where every joint came
    within `tolerance` of it after the previous one; stops at the first frame never reached."""
    error = angle_errors(np.asarray(joints.positions)[:, None, :], key_frames[None])   # (samples, K, 7)
    worst = error.max(axis=2)
    reached, i = [], 0
    for k in range(len(key_frames)):
        inside = np.flatnonzero(worst[i:, k] <= tolerance)
        if not len(inside):
            break
        start = i + inside[0]
        end = start + (np.argmax(worst[start:, k] > tolerance) or len(worst) - start)
        closest = start + int(np.argmin(worst[start:end, k]))
        reached.append((joints.times[start], error[closest, k]))
        i = end
    return reached


def assert_waved(joints: Joints) -> None:
    """The right arm went through every key frame of the wave in order (shoulder pan and elbow
    swinging 30 deg each way, the other joints held), then tucked."""
    key_frames = wave_key_frames()
    reached = reached_in_order(joints, key_frames, WAVE_TOLERANCE)
    for k, (t, error) in enumerate(reached):
        worst = int(np.argmax(error))
        print(f"key frame {k + 1} reached at sim {t:.2f} s, closest {np.degrees(error[worst]):.2f} deg "
              f"off ({joints.names[worst]})")
    assert len(reached) == len(key_frames), \
        f"the arm reached only {len(reached)} of the wave's {len(key_frames)} key frames"
    tucked = np.array([TUCK_PRESETS["r_arm_tucked"][name] for name in joints.names])
    assert np.degrees(angle_errors(np.asarray(joints.positions[-1]), tucked)).max() < 1.0, \
        f"the right arm did not tuck back: {np.degrees(joints.positions[-1]).round(1)}"


def test_wave_hello_waves_the_right_arm_and_tucks_it_back():
    joints = Joints(ARM_JOINTS["right"])
    done, _, _ = run_launched(str(WAVE.relative_to(REPO)), joints=joints)
    assert_succeeded(done, "wave_hello")
    assert "  < wave -> succeeded" in done.stdout, done.stdout[-3000:]
    assert_waved(joints)


@pytest.mark.long      # every manipulation behavior below situates first; this measures the stub alone
def test_situate_stands_the_robot_before_the_task_frame():
    """The stub alone, on the drawers: the base ends 62 cm out from the handle, 18 cm to its
    left (the right shoulder before it), facing it; the right arm out, the head on the handle."""
    done, truth, _ = run_launched("behaviors/stubs/situate.yaml", "--deployment", "bedroom_drawers",
                                  env={"ROSCO_START_POSE": "bedroom_drawers"})
    assert_succeeded(done, "situate")
    pose = truth.last.robot_pose
    handle_x, handle_y = 2.5, 7.72 - 0.29              # the top drawer's bar (mechanisms.yaml)
    yaw = math.degrees(2 * math.atan2(pose.orientation[2], pose.orientation[3]))
    assert pose.position[0] == pytest.approx(handle_x - 0.18, abs=0.05)
    assert pose.position[1] == pytest.approx(handle_y - 0.62, abs=0.05)
    assert yaw == pytest.approx(90.0, abs=4.0)


def assert_light_toggled(truth: Truth, switch: str, output: str = "") -> bool:
    """The switch flipped and the light of the room it controls changed with it; returns the
    light's state before. `output`: the run's, shown when it did not flip."""
    states = truth.series(switch)
    room = states[0]["controls"]
    before, after = (json.loads(m.lights_json)[room] for m in (truth.first, truth.last))
    assert states[-1]["on"] is not states[0]["on"], \
        f"switch {switch} stayed {'on' if states[0]['on'] else 'off'}\n{output[-3000:]}"
    assert after is not before, f"{switch} was flipped but the {room} light stayed {'on' if before else 'off'}"
    return before


def assert_rocker_on(truth: Truth, rocker: str) -> bool:
    """The rocker ends on, and so does the lamp it controls; returns whether it was on before
    (after another run it may be: pressing its top half must leave it on)."""
    states = truth.series(rocker)
    assert states[-1]["on"] is True, (states[0], states[-1])
    lamp = f"{states[-1]['controls']}/{states[-1]['lamp']}"
    assert json.loads(truth.last.lights_json)[lamp] is True, truth.last.lights_json
    return states[0]["on"]


def assert_door_unlocked(truth: Truth) -> None:
    assert any(state["pressed"] for state in truth.series("closet_button")), "the button was never pressed"
    door = truth.series("closet_door")
    assert door[0]["locked"] is True and door[-1]["locked"] is False, (door[0], door[-1])


def assert_top_drawer_opened(truth: Truth) -> None:
    drawers = truth.series("bedroom_drawers")
    assert drawers[0] == {"top": pytest.approx(0.0, abs=0.005), "middle": pytest.approx(0.0, abs=0.005),
                          "bottom": pytest.approx(0.0, abs=0.005)}
    print(f"top drawer: {drawers[-1]['top'] * 100:.1f} cm out")
    assert drawers[-1]["top"] >= 0.20, f"the top drawer is only {drawers[-1]['top'] * 100:.1f} cm out"
    assert drawers[-1]["middle"] < 0.01 and drawers[-1]["bottom"] < 0.01
    assert json.loads(truth.last.held_json) == {"left": "", "right": ""}, "the gripper did not let go"


def assert_handed_over(truth: Truth) -> None:
    """The person holds the box the robot held, in their hand drawn back to their lap."""
    held = truth.held()
    assert "pill_box" in held, "the robot never held the pill box"
    assert truth.series("person")[0]["holding"] == ""
    person, box = truth.series("person")[-1], truth.series("pill_box")[-1]
    print(f"the person holds {person['holding']!r}; it is at {np.round(box['xyz'], 3).tolist()}")
    assert person["holding"] == "pill_box", f"the person holds {person['holding']!r}"
    assert held[-1] == "", "the robot still holds it"
    # Kept: in the person's hand, drawn back to their lap (people.yaml), not dropped.
    assert np.linalg.norm(np.subtract(box["xyz"], person["hand_xyz"])) < 0.1, (box, person)
    assert box["xyz"][2] > 0.6 and box["xyz"][0] < 1.0, box


def test_light_switch_toggles_the_living_room_light():
    done, truth, _ = run_launched("--deployment", "living_light", env={"ROSCO_START_POSE": "living_light"})
    assert_succeeded(done, "light_switch")
    assert assert_light_toggled(truth, "living_light", done.stdout) is True, \
        "the living room light was off to begin with"


@pytest.mark.long      # make test's 15 min: the light switch's run covers the same blocks
def test_rocker_switch_presses_the_living_room_rocker_on():
    done, truth, _ = run_launched("--deployment", "living_rocker", env={"ROSCO_START_POSE": "living_rocker"})
    assert_succeeded(done, "rocker_switch")
    assert assert_rocker_on(truth, "living_rocker") is False, "the living room rocker was on to begin with"



# In `make test-long`, not `make test`: press_button sometimes reports succeeded without having
# pressed the button, even from a fresh set (1 of 3 full fresh-clone runs on 2026-12-19; and
# every time after another behavior, see the xfail below). The behavior's success rests on its
# motions ending, not on a sensed press: issue 15 fixes that; then this comes back to make test.
@pytest.mark.long
def test_press_button_unlocks_the_closet_door():
    done, truth, _ = run_launched("--deployment", "closet_button", env={"ROSCO_START_POSE": "closet_button"})
    assert_succeeded(done, "press_button")
    assert_door_unlocked(truth)


@pytest.mark.long      # make test's 15 min: handoff covers holding and letting go
def test_drop_in_trash_puts_the_held_object_in_the_bin():
    done, truth, _ = run_launched("--deployment", "living_trash",
                                  env={"ROSCO_START_POSE": "living_trash", "ROSCO_START_HOLDING": "right:pill_box"})
    assert_succeeded(done, "drop_in_trash")
    assert "pill_box" in truth.held(), "it never held the box"
    assert truth.series("living_trash")[0]["contents"] == []
    assert truth.series("living_trash")[-1]["contents"] == ["pill_box"], truth.series("pill_box")[-1]
    assert truth.held()[-1] == ""


def test_open_drawer_opens_the_top_drawer():
    done, truth, _ = run_launched("--deployment", "bedroom_drawers", env={"ROSCO_START_POSE": "bedroom_drawers"})
    assert_succeeded(done, "open_drawer")
    assert_top_drawer_opened(truth)


def test_handoff_gives_the_held_object_to_the_person():
    done, truth, _ = run_launched("--deployment", "person",
                                  env={"ROSCO_START_POSE": "person", "ROSCO_START_HOLDING": "right:pill_box"})
    assert_succeeded(done, "handoff")
    assert_handed_over(truth)


class Tour:
    """One launched default set that a test drives from deployment to deployment, as a user
    would: park the robot in front of the next one (a behavior of its own: tuck, navigate to
    the named pose on the map, point the head), then `rosco run --deployment NAME`."""

    def __init__(self, bus: Bus) -> None:
        self.bus = bus
        self.folder = rosco_home() / "library"          # where a user's own behavior files may be
        self.folder.mkdir(parents=True, exist_ok=True)
        self.truth = Truth()
        self.poses = site("default").robot_start.poses
        bus.subscribe("sim/ground_truth", ground_truth_t, self.truth.messages.append)

    def run(self, behavior: str, *args: str, joints: Joints | None = None) -> Truth:
        """Runs to `succeeded` on the running set; the ground truth heard meanwhile."""
        start = len(self.truth.messages)
        sub = self.bus.subscribe("joint_states", joint_state_t, joints.on_state) if joints else None
        began = time.monotonic()
        done = rosco_run(*args)
        if sub is not None:
            self.bus.unsubscribe(sub)
        leg = Truth(self.truth.messages[start:])
        sim_s = (leg.last.header.utime - leg.first.header.utime) / 1e6 if leg.messages else 0.0
        print(f"{' '.join(args)}: {time.monotonic() - began:.0f} s (sim {sim_s:.0f} s)")
        assert_succeeded(done, behavior)
        assert leg.messages, "no ground truth heard during the run"
        return leg

    def park(self, pose_name: str) -> None:
        pose = self.poses[pose_name]
        pan, tilt = pose.head_deg or (0.0, 0.0)
        name = f"park_{pose_name}"
        path = self.folder / f"{name}.yaml"
        path.write_text(yaml.safe_dump({
            "format": 1, "name": name, "outcomes": ["succeeded", "aborted"], "start": "tuck_arms",
            "states": {
                "tuck_arms": {"block": "tuck", "params": {"left": True, "right": True},
                              "transitions": {"succeeded": "drive", "aborted": "aborted"}},
                "drive": {"block": "navigate", "params": {"frame": "map", "x": pose.xyz[0], "y": pose.xyz[1],
                                                          "yaw": pose.rpy_deg[2]},
                          "transitions": {"succeeded": "look", "aborted": "aborted"}},
                "look": {"block": "move_head", "params": {"key_frames": [{"pan": pan, "tilt": tilt, "time": 1.5}]},
                         "transitions": {"succeeded": "succeeded", "aborted": "aborted"}}}}, sort_keys=False))
        truth = self.run(name, str(path)).last.robot_pose
        off_m = math.dist(truth.position[:2], pose.xyz[:2])
        off_deg = abs(math.remainder(math.degrees(2 * math.atan2(truth.orientation[2], truth.orientation[3]))
                                     - pose.rpy_deg[2], 360.0))
        print(f"parked {off_m * 100:.1f} cm, {off_deg:.1f} deg from {pose_name} (ground truth)")
        # navigate stops within 5 cm and 3 deg of its estimate; the estimate is a few cm off truth
        assert off_m < PARK_TOLERANCE_M and off_deg < PARK_TOLERANCE_DEG, f"parked off {pose_name}"


@pytest.mark.long
@pytest.mark.timeout(TOUR_TIMEOUT_S)
def test_one_set_tours_the_deployments_of_the_default_home():
    """Every shipped behavior, on every deployment of the home that has one (but the closet's
    button: see the next test), one after the other on the same robot in the same world:
    handing the box over first (it starts holding it), waving, then the living room, the
    kitchen and closet, the bedroom. Each leg is judged by ground truth like the single runs;
    the second deployments of the light switch and rocker (kitchen, closet, bedroom) run only
    here."""
    with launched("default", env={**CALIBRATED, "ROSCO_START_POSE": "person",
                                  "ROSCO_START_HOLDING": "right:pill_box"}) as set_, \
            Bus("shipped-tour-test") as bus:
        print(f"the set's logs: {set_.log_dir}")
        tour = Tour(bus)
        assert_handed_over(tour.run("handoff", "--deployment", "person"))
        tour.park("living_light")
        joints = Joints(ARM_JOINTS["right"])
        tour.run("wave_hello", str(WAVE), joints=joints)
        assert_waved(joints)
        assert_light_toggled(tour.run("light_switch", "--deployment", "living_light"), "living_light")
        tour.park("living_rocker")
        assert assert_rocker_on(tour.run("rocker_switch", "--deployment", "living_rocker"), "living_rocker") is False
        tour.park("kitchen_light")
        assert_light_toggled(tour.run("light_switch", "--deployment", "kitchen_light"), "kitchen_light")
        tour.park("closet_rocker")
        assert_rocker_on(tour.run("rocker_switch", "--deployment", "closet_rocker"), "closet_rocker")
        tour.park("bedroom_light")
        assert_light_toggled(tour.run("light_switch", "--deployment", "bedroom_light"), "bedroom_light")
        tour.park("bedroom_drawers")
        assert_top_drawer_opened(tour.run("open_drawer", "--deployment", "bedroom_drawers"))


@pytest.mark.long
@pytest.mark.xfail(strict=True, raises=AssertionError, reason=(
    "after another behavior ran in the set (light_switch or rocker_switch), press_button on "
    "closet_button does not press: its press skips all 4 waypoints (wrist flex held at its 0 "
    "limit) yet succeeds, or situate's navigate stops at a wall 'the map does not show'; from a "
    "fresh set, after parking only or after raising the torso only, it presses"))
def test_press_button_unlocks_the_door_after_another_behavior():
    with launched("default", env={"ROSCO_START_POSE": "kitchen_light"}) as set_, Bus("shipped-tour-test") as bus:
        print(f"the set's logs: {set_.log_dir}")
        tour = Tour(bus)
        assert_light_toggled(tour.run("light_switch", "--deployment", "kitchen_light"), "kitchen_light")
        tour.park("closet_button")
        assert_door_unlocked(tour.run("press_button", "--deployment", "closet_button"))
