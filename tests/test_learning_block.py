"""The `learning` container block: it asks the learner where to act, runs its child there, and
reports; retries in execute mode; one labelled try in train mode.

The learner here is a real pair of action servers over LCM that answer as the learner would,
with scripted points and verdicts, so what is tested is the block's handling of them: where
the task frame is while the child runs, what it sends back, and which outcome it ends with.
"""
from __future__ import annotations

from pathlib import Path
from typing import Iterator

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from executive.behavior import BehaviorError, load_behavior
from executive.blocks.learning import VERIFICATIONS
from executive.engine import Executor
from executive.services import Services
from lcmtypes import learn_classify_result_t, learn_report_result_t
from learning.verify import names as verification_names
from rosco.actions import ActionServer
from rosco.bus import Bus
from rosco.channels import LEARN_CLASSIFY, LEARN_REPORT
from rosco.clock import Clock
from rosco.frames import Transform

BEHAVIOR = """
format: 1
name: learning_test
start: learned
states:
  learned:
    block: learning
    params: {{action: switch_off, mode: {mode}, verify: light_switch, offset: 5, retries: 2}}
    machine:
      start: where
      outcomes: [succeeded, aborted]
      states:
        where:
          block: freeze_frame
          params: {{source: task_frame, parent: odom}}
          transitions: {{succeeded: succeeded, aborted: aborted}}
    transitions: {{succeeded: succeeded, failed: aborted, nothing_to_try: succeeded, aborted: aborted}}
"""
# The deployment's task frame: 1 m ahead, its x (out of the wall) along odom's y.
TASK = Transform(np.array([1.0, 0.0, 1.2]), Rotation.from_euler("z", 90, degrees=True))


class FakeLearner:
    """learner/classify and learner/report_result answering from scripts, recording their goals
    and where the child froze the task frame at each report."""

    def __init__(self, bus: Bus, services: Services, points: list[tuple[float, float, float] | None],
                 verdicts: list[bool]) -> None:
        self.services, self.points, self.verdicts = services, list(points), list(verdicts)
        self.classified, self.reported, self.frames_seen = [], [], []
        clock = Clock(bus)
        self.servers = [ActionServer(bus, clock, LEARN_CLASSIFY, self.classify).start(),
                        ActionServer(bus, clock, LEARN_REPORT, self.report).start()]

    def classify(self, handle) -> learn_classify_result_t:
        self.classified.append(handle.goal)
        point = self.points.pop(0)
        result = learn_classify_result_t()
        result.found, result.scan, result.candidate = point is not None, len(self.classified), 7
        result.reason = "boundary" if point is not None else "converged"
        if point is not None:
            result.point_in_task = list(point)
            result.point = [float(v) for v in TASK.apply(point)]
        return result

    def report(self, handle) -> learn_report_result_t:
        self.reported.append(handle.goal)
        self.frames_seen.append(self.services.named_frame("where"))
        result = learn_report_result_t()
        result.success = self.verdicts.pop(0)
        result.label, result.text = len(self.reported), "the image changed" if result.success else "no change"
        return result

    def close(self) -> None:
        for server in self.servers:
            server.close()


@pytest.fixture
def bus() -> Iterator[Bus]:
    with Bus("learning-block-test") as b:
        yield b


@pytest.fixture
def services(bus: Bus) -> Iterator[Services]:
    s = Services(bus)
    s.set_frame("task_frame", "odom", TASK)
    yield s
    s.close()


def run(tmp_path: Path, services: Services, mode: str = "execute") -> Executor:
    path = tmp_path / "learning_test.yaml"
    path.write_text(BEHAVIOR.format(mode=mode))
    executor = Executor(load_behavior(path), services)
    executor.run()
    return executor


def test_execute_retries_elsewhere_after_a_failure_with_the_task_frame_at_each_point(tmp_path, bus, services):
    learner = FakeLearner(bus, services, points=[(0.0, 0.02, 0.01), (0.0, -0.01, 0.0)], verdicts=[False, True])
    try:
        executor = run(tmp_path, services)
    finally:
        learner.close()
    assert executor.outcome == "succeeded"
    assert executor.nodes["learned"].outcome == "succeeded"
    assert executor.nodes["learned/where"].outcome == "succeeded"      # the child's nodes report too
    assert [g.n_failed for g in learner.classified] == [0, 1] and list(learner.classified[1].failed) == [1]
    assert [g.mode for g in learner.classified] == ["execute", "execute"]
    assert [g.source for g in learner.reported] == ["execution", "retry"]
    assert all(g.header.frame_id == "odom" for g in learner.classified)
    # Inside the child the task frame was the learned point, 5 cm out along the surface normal
    # (the task frame's x, odom's y here), with the deployment's orientation.
    for (parent, frame), point in zip(learner.frames_seen, [(0.0, 0.02, 0.01), (0.0, -0.01, 0.0)]):
        assert parent == "odom"
        expected = TASK.apply(point) + 0.05 * np.array([0.0, 1.0, 0.0])
        assert np.allclose(frame.translation, expected, atol=1e-9)
        assert (frame.rotation.inv() * TASK.rotation).magnitude() < 1e-9
    parent, after = services.named_frame("task_frame")    # and the deployment's again afterwards
    assert parent == "odom" and np.allclose(after.translation, TASK.translation)
    assert "try 2: boundary at (0.0, -1.0, 0.0) cm" in executor.nodes["learned"].reason
    assert "label 2: the image changed" in executor.nodes["learned"].reason


def test_execute_fails_after_its_retries(tmp_path, bus, services):
    learner = FakeLearner(bus, services, points=[(0.0, 0.0, 0.0)] * 3, verdicts=[False] * 3)
    try:
        executor = run(tmp_path, services)
    finally:
        learner.close()
    assert executor.nodes["learned"].outcome == "failed" and executor.outcome == "aborted"
    assert len(learner.reported) == 3           # the first try and retries: 2


def test_the_runs_learning_mode_overrides_the_node_and_train_labels_one_try(tmp_path, bus, services):
    learner = FakeLearner(bus, services, points=[(0.0, 0.0, 0.0)], verdicts=[False])
    services.learning_mode = "train"
    try:
        executor = run(tmp_path, services, mode="execute")
    finally:
        learner.close()
    assert executor.nodes["learned"].outcome == "failed"
    assert [g.mode for g in learner.classified] == ["train"] and [g.source for g in learner.reported] == ["practice"]


@pytest.mark.parametrize("verdict, outcome", [(True, "succeeded"), (False, "failed")])
def test_baseline_mode_acts_once_where_the_learner_says_and_is_judged_without_a_label(tmp_path, bus, services,
                                                                                    verdict, outcome):
    learner = FakeLearner(bus, services, points=[(0.0, 0.0, 0.0)], verdicts=[verdict])
    try:
        executor = run(tmp_path, services, mode="baseline")
    finally:
        learner.close()
    assert executor.nodes["learned"].outcome == outcome       # no retry after a failure
    assert [g.mode for g in learner.classified] == ["baseline"] and [g.source for g in learner.reported] == ["baseline"]
    assert "baseline try: " in executor.nodes["learned"].reason and "label" not in executor.nodes["learned"].reason


def test_nothing_to_try_ends_training_without_running_the_child(tmp_path, bus, services):
    learner = FakeLearner(bus, services, points=[None], verdicts=[])
    try:
        executor = run(tmp_path, services, mode="train")
    finally:
        learner.close()
    assert executor.nodes["learned"].outcome == "nothing_to_try"
    assert executor.nodes["learned/where"].status == "pending", executor.nodes["learned/where"]
    assert not learner.reported
    assert "nothing to try (converged)" in executor.nodes["learned"].reason


def test_without_a_learner_the_node_aborts_and_names_it(tmp_path, services):
    executor = run(tmp_path, services)
    assert executor.nodes["learned"].outcome == "aborted"
    assert "learner/classify" in executor.nodes["learned"].reason


def test_the_blocks_verification_choices_are_the_learners_functions():
    assert sorted(VERIFICATIONS) == sorted(verification_names())


def test_a_learning_node_outside_the_allowed_offsets_is_refused(tmp_path):
    path = tmp_path / "learning_test.yaml"
    path.write_text(BEHAVIOR.format(mode="execute").replace("offset: 5", "offset: 50"))
    with pytest.raises(BehaviorError, match="offset"):
        load_behavior(path)
