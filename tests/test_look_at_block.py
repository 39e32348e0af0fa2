"""look_at: after pointing the head at a frame on a tag (the deployment's task frame), the tag is
looked at again, so that the frame is put back on the device after the base drove up to it.

Regression test of 2026-12-20: practice bound the task frame at a practice pose 2 m away, drove
up, and the first try of every view acted 6-20 cm off the switch (odometry drift), which made the
stop rule fire on views whose candidates missed the device. Real action servers over LCM stand in
for arm/look_at and perception/detect_tags, answering as those would.
"""
from __future__ import annotations

from pathlib import Path
from typing import Iterator

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from executive.behavior import load_behavior
from executive.engine import Executor
from executive.services import Services
from lcmtypes import detect_tags_result_t, head_result_t
from rosco.actions import ActionServer
from rosco.bus import Bus
from rosco.channels import DETECT_TAGS, LOOK_AT
from rosco.clock import Clock
from rosco.frames import Transform

BEHAVIOR = """
format: 1
name: look_test
start: look
states:
  look:
    block: look_at
    params: {{frame: {frame}}}
    transitions: {{succeeded: succeeded, aborted: aborted}}
"""


class Head:
    """arm/look_at and perception/detect_tags, recording their goals; the tag is in view or not."""

    def __init__(self, bus: Bus, tag_in_view: bool) -> None:
        clock = Clock(bus)
        self.looks, self.detections, self.tag_in_view = [], [], tag_in_view
        self.servers = [ActionServer(bus, clock, LOOK_AT, self.look).start(),
                        ActionServer(bus, clock, DETECT_TAGS, self.detect).start()]

    def look(self, handle) -> head_result_t:
        self.looks.append(handle.goal)
        return head_result_t()

    def detect(self, handle) -> detect_tags_result_t:
        self.detections.append(handle.goal)
        result = detect_tags_result_t()
        if not self.tag_in_view:
            result.missing, result.n_missing = list(handle.goal.ids), len(handle.goal.ids)
        return result

    def close(self) -> None:
        for server in self.servers:
            server.close()


@pytest.fixture
def services() -> Iterator[Services]:
    with Bus("look-at-block-test") as bus:
        s = Services(bus)
        s.set_frame("task_frame", "tag_3", Transform(np.array([0.13, -0.1, 0.0]), Rotation.identity()))
        yield s
        s.close()


def run(tmp_path: Path, services: Services, frame: str) -> Executor:
    path = tmp_path / "look_test.yaml"
    path.write_text(BEHAVIOR.format(frame=frame))
    executor = Executor(load_behavior(path), services)
    executor.run()
    return executor


@pytest.mark.parametrize("in_view, said", [(True, "tag 3 seen again from here"),
                                           (False, "tag 3 not in view: its last pose is kept")])
def test_looking_at_the_task_frame_looks_at_its_tag_again(tmp_path, services, in_view, said):
    head = Head(services.bus, in_view)
    try:
        executor = run(tmp_path, services, "task_frame")
    finally:
        head.close()
    assert executor.outcome == "succeeded"          # a tag out of view keeps its last pose: no abort
    assert [g.frame for g in head.looks] == ["task_frame"]
    assert [(list(g.ids), g.timeout_s) for g in head.detections] == [([3], 0.0)]
    assert said in executor.nodes["look"].reason


def test_looking_at_a_frame_on_no_tag_asks_perception_nothing(tmp_path, services):
    head = Head(services.bus, True)
    try:
        executor = run(tmp_path, services, "odom")
    finally:
        head.close()
    assert executor.outcome == "succeeded" and len(head.looks) == 1 and not head.detections
