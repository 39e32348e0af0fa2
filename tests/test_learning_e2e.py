"""The learner in the launched set, end to end (`make test-long`: about 15 minutes).

A user's path: the light switch pair (behaviors/learning/living_light_off.yaml and living_light_on.yaml) is
initialised from its learning nodes with `rosco learn init`, the robot practises switching the
light off from scratch (switching it on after each success, to reset it), the learner is killed
with SIGKILL in the middle of practice and comes back with its dataset intact, practice goes on
from the last committed label, and then `rosco learn run` switches the light off and on where
the learner predicts success. Every effect is checked on the simulator's ground truth, which
only tests read.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from lcmtypes import ground_truth_t, learn_feedback_t, learn_practice_goal_t
from learning.store import LearnerStore
from rosco.actions import ActionClient, GoalStatus
from rosco.bus import Bus
from rosco.channels import LEARN_PRACTICE
from rosco.clock import Clock
from rosco.launch.handle import launched
from rosco.paths import rosco_home
from tests.support import wait_for

REPO = Path(__file__).resolve().parents[1]
FIRST_LABELS = 3          # practice before the kill: at least this many, and a failed try just labelled
BUDGET = 10               # labels of living_light_off in all
PRACTICE_TIMEOUT_S = 1500
RUN_TIMEOUT_S = 600


def rosco(*args: str, timeout: float = RUN_TIMEOUT_S) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "rosco.cli", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=REPO, env=os.environ.copy())


class Lights:
    """The living room light over the run, from the simulator's ground truth."""

    def __init__(self) -> None:
        self.states: list[bool] = []

    def on_truth(self, msg: ground_truth_t) -> None:
        self.states.append(bool(json.loads(msg.lights_json)["living_room"]))

    def now(self) -> bool:
        return self.states[-1]


def practise(bus: Bus, labels: int, kill_after_failure_at: int = 0,
             kill=None) -> tuple[GoalStatus | None, str, list[learn_feedback_t], int]:
    """Practice of living_light_off for `labels` labels; with `kill`, it is called once the
    `kill_after_failure_at`-th label or a later one is a failure (the device is untouched then).
    Returns the practice's end and its text, its feedback and the label count at the kill (0: none)."""
    heard: list[learn_feedback_t] = []
    killed_at: list[int] = []

    def on_feedback(msg: learn_feedback_t) -> None:
        heard.append(msg)
        if kill is not None and not killed_at and msg.phase == "try" and msg.text.endswith("failed") \
                and msg.labels >= kill_after_failure_at:
            killed_at.append(msg.labels)
            kill()
    client = ActionClient(bus, Clock(bus), LEARN_PRACTICE)
    goal = learn_practice_goal_t()
    goal.action, goal.max_labels, goal.home = "living_light_off", labels, "default"
    handle = client.send_goal(goal, feedback_cb=on_feedback, server_timeout=30.0)
    handle.wait(PRACTICE_TIMEOUT_S)
    client.close()
    return handle.status, handle.text, heard, (killed_at or [0])[0]


def logs(tmp_path: Path) -> str:
    """The learner's and the executive's last log lines, for a failure's message."""
    return "".join(f"--- {name}\n" + "".join((tmp_path / "logs" / f"{name}.log").read_text().splitlines(True)[-25:])
                   for name in ("learner", "executive"))


@pytest.mark.long
@pytest.mark.timeout(2400)
def test_the_light_pair_is_learned_from_scratch_survives_a_killed_learner_and_switches_the_light(tmp_path):
    lights = Lights()
    env = {"ROSCO_RTF": "max", "ROSCO_START_POSE": "living_light"}
    with launched("default", log_dir=tmp_path / "logs", env=env) as handle, Bus("learning-e2e") as bus:
        bus.subscribe("sim/ground_truth", ground_truth_t, lights.on_truth)
        for name in ("living_light_off", "living_light_on"):
            done = rosco("learn", "init", f"behaviors/learning/{name}.yaml", "--deployment", "living_light", timeout=60)
            assert done.returncode == 0, done.stdout + done.stderr
        assert wait_for(lambda: lights.states, 10) and lights.now(), "the living room light should start on"

        first_pid = handle.process("learner").pid
        status, text, heard, killed_at = practise(bus, BUDGET, FIRST_LABELS,
                                                  kill=lambda: os.kill(first_pid, signal.SIGKILL))
        assert killed_at >= FIRST_LABELS, f"{status}: {text}; {[(m.phase, m.text) for m in heard]}\n" + logs(tmp_path)
        assert status is GoalStatus.LOST, f"practice should have lost its learner, ended {status}"
        assert handle.wait_until(lambda s: any(p.name == "learner" and p.state == "running" and p.pid != first_pid
                                               for p in s.processes), 30), handle.tail()
        with LearnerStore("default", root=rosco_home() / "learning") as store:
            assert store.check() == []
            kept = store.labels("living_light_off")
        # Every label committed before the kill is there, numbered without a gap; the one just
        # before it was the failure. (The run under way may add one more through the new learner.)
        assert [label.n for label in kept] == list(range(1, len(kept) + 1))
        assert len(kept) >= killed_at and kept[killed_at - 1].label == -1, kept

        # The run the kill interrupted ends by itself; practice then goes on from the last label.
        assert wait_for(lambda: rosco("status").stdout.find("idle") >= 0, 120)
        status, text, heard, _ = practise(bus, BUDGET - len(kept))
        assert status is GoalStatus.SUCCEEDED, f"{status}: {text}\n" + logs(tmp_path)
        with LearnerStore("default", root=rosco_home() / "learning") as store:
            labels = store.labels("living_light_off")
            assert store.check() == []
        assert [label.n for label in labels] == list(range(1, len(labels) + 1))
        assert labels[:len(kept)] == kept and len(labels) >= BUDGET
        assert {label.label for label in labels} == {-1, 1}, "practice should have seen both outcomes"
        assert lights.now(), "after practice the complement should have switched the light back on"

        done = rosco("learn", "run", "living_light_off")
        assert done.returncode == 0 and not lights.now(), done.stdout[-3000:] + done.stderr[-2000:] + logs(tmp_path)
        done = rosco("learn", "run", "living_light_on")
        assert done.returncode == 0 and lights.now(), done.stdout[-3000:] + done.stderr[-2000:] + logs(tmp_path)
