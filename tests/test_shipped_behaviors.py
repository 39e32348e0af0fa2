"""The shipped behaviors: all valid, and each runs to `succeeded` in a launched default set.

Each end-to-end test is what a user does: park the robot where it sees the deployment's tag
(ROSCO_START_POSE, read by the simulator and the base alike), then `rosco run --deployment NAME
--launch default`. The physical effect is checked on the simulator's ground truth, which only
tests read.
"""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from lcmtypes import ground_truth_t

from executive.behavior import load_behavior
from rosco.bus import Bus

REPO = Path(__file__).resolve().parents[1]
SHIPPED = sorted((REPO / "behaviors").rglob("*.yaml"))
RUN_TIMEOUT_S = 420


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: str(p.relative_to(REPO)))
def test_every_shipped_behavior_validates(path: Path):
    assert load_behavior(path).walk()


class Truth:
    """Every ground-truth message of the run, decoded."""

    def __init__(self) -> None:
        self.messages: list[ground_truth_t] = []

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


def run_launched(*args: str, env: dict[str, str] | None = None) -> tuple[subprocess.CompletedProcess, Truth, float]:
    """`rosco run ARGS --launch default` with `env`, hearing the ground truth all along."""
    truth = Truth()
    with Bus("shipped-behavior-test") as bus:
        bus.subscribe("sim/ground_truth", ground_truth_t, truth.messages.append)
        started = time.monotonic()
        done = subprocess.run([sys.executable, "-m", "rosco.cli", "run", *args, "--launch", "default"],
                              capture_output=True, text=True, timeout=RUN_TIMEOUT_S, cwd=REPO,
                              env={**os.environ, **(env or {})})
        took = time.monotonic() - started
    assert truth.messages, "no ground truth heard from the launched simulator"
    print(f"{' '.join(args)}: {took:.0f} s (sim {truth.last.header.utime / 1e6:.0f} s)")
    return done, truth, took


def assert_succeeded(done: subprocess.CompletedProcess, behavior: str) -> None:
    assert done.returncode == 0 and f"{behavior}: succeeded" in done.stdout, \
        done.stdout[-4000:] + done.stderr[-3000:]


def test_wave_hello_runs_to_succeeded_in_a_launched_set():
    done = subprocess.run([sys.executable, "-m", "rosco.cli", "run", "behaviors/wave_hello.yaml",
                           "--launch", "default"], capture_output=True, text=True, timeout=300, cwd=REPO)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert "  < wave -> succeeded" in done.stdout and "wave_hello: succeeded" in done.stdout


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


def test_light_switch_toggles_the_living_room_light():
    done, truth, _ = run_launched("--deployment", "living_light", env={"ROSCO_START_POSE": "living_light"})
    assert_succeeded(done, "light_switch")
    before, after = (json.loads(m.lights_json)["living_room"] for m in (truth.first, truth.last))
    assert before is True and after is False, "the switch was swiped but the light did not change"


def test_rocker_switch_presses_the_living_room_rocker_on():
    done, truth, _ = run_launched("--deployment", "living_rocker", env={"ROSCO_START_POSE": "living_rocker"})
    assert_succeeded(done, "rocker_switch")
    rocker = truth.series("living_rocker")
    assert rocker[0]["on"] is False and rocker[-1]["on"] is True, (rocker[0], rocker[-1])


def test_press_button_unlocks_the_closet_door():
    done, truth, _ = run_launched("--deployment", "closet_button", env={"ROSCO_START_POSE": "closet_button"})
    assert_succeeded(done, "press_button")
    assert any(state["pressed"] for state in truth.series("closet_button")), "the button was never pressed"
    door = truth.series("closet_door")
    assert door[0]["locked"] is True and door[-1]["locked"] is False, (door[0], door[-1])


def test_drop_in_trash_puts_the_held_object_in_the_bin():
    done, truth, _ = run_launched("--deployment", "living_trash",
                                  env={"ROSCO_START_POSE": "living_trash", "ROSCO_START_HOLDING": "right:pill_box"})
    assert_succeeded(done, "drop_in_trash")
    assert "pill_box" in [json.loads(m.held_json)["right"] for m in truth.messages], "it never held the box"
    assert truth.series("living_trash")[0]["contents"] == []
    assert truth.series("living_trash")[-1]["contents"] == ["pill_box"], truth.series("pill_box")[-1]
    assert json.loads(truth.last.held_json)["right"] == ""


def test_open_drawer_opens_the_top_drawer():
    done, truth, took = run_launched("--deployment", "bedroom_drawers", env={"ROSCO_START_POSE": "bedroom_drawers"})
    assert_succeeded(done, "open_drawer")
    drawers = truth.series("bedroom_drawers")
    assert drawers[0] == {"top": pytest.approx(0.0, abs=0.005), "middle": pytest.approx(0.0, abs=0.005),
                          "bottom": pytest.approx(0.0, abs=0.005)}
    print(f"top drawer: {drawers[-1]['top'] * 100:.1f} cm out")
    assert drawers[-1]["top"] >= 0.20, f"the top drawer is only {drawers[-1]['top'] * 100:.1f} cm out"
    assert drawers[-1]["middle"] < 0.01 and drawers[-1]["bottom"] < 0.01
    assert json.loads(truth.last.held_json) == {"left": "", "right": ""}, "the gripper did not let go"


def test_handoff_gives_the_held_object_to_the_person():
    done, truth, _ = run_launched("--deployment", "person",
                                  env={"ROSCO_START_POSE": "person", "ROSCO_START_HOLDING": "right:pill_box"})
    assert_succeeded(done, "handoff")
    held = [json.loads(m.held_json)["right"] for m in truth.messages]
    assert "pill_box" in held, "the robot never held the pill box"
    assert truth.series("person")[0]["holding"] == ""
    person, box = truth.series("person")[-1], truth.series("pill_box")[-1]
    print(f"the person holds {person['holding']!r}; it is at {np.round(box['xyz'], 3).tolist()}")
    assert person["holding"] == "pill_box", f"the person holds {person['holding']!r}"
    assert held[-1] == "", "the robot still holds it"
    # Kept: in the person's hand, drawn back to their lap (people.yaml), not dropped.
    assert np.linalg.norm(np.subtract(box["xyz"], person["hand_xyz"])) < 0.1, (box, person)
    assert box["xyz"][2] > 0.6 and box["xyz"][0] < 1.0, box
