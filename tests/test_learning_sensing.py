"""What the learner senses for a verdict: regression test of a first drawer try that aborted
because the tool frame was looked up before the first tf message reached a buffer made for it."""
from __future__ import annotations

import threading

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from learning.sensing import FIXED_FRAME, Sensors, SensingError
from pr2_description import TOOL_FRAMES
from rosco.bus import Bus
from rosco.clock import Clock
from rosco.frames import Transform, publish_transforms, transform_msg

TOOL = Transform(np.array([1.5, -0.2, 0.8]), Rotation.identity())


def test_the_tool_frame_is_waited_for_when_tf_arrives_after_the_subscription():
    bus = Bus("test-sensing").start()
    clock = Clock(bus, "wall")
    sensors = Sensors(bus, clock)
    stop = threading.Event()

    def robot_state() -> None:     # starts publishing 0.3 s after the sensor is asked
        stop.wait(0.3)
        while not stop.wait(0.05):
            utime = int(clock.now() * 1e6)
            publish_transforms(bus, [transform_msg(FIXED_FRAME, TOOL_FRAMES["right"], utime, TOOL)])

    publisher = threading.Thread(target=robot_state, daemon=True)
    publisher.start()
    try:
        snapshot = sensors.snapshot(("tool_xyz",), "right", None)
        np.testing.assert_allclose(snapshot.tool_xyz, TOOL.translation)
        assert snapshot.rgb is None and snapshot.gripper_gap_m is None
    finally:
        stop.set()
        publisher.join()
        sensors.close()
        bus.close()


def test_no_tool_frame_at_all_is_a_sensing_error_that_says_what_to_start():
    bus = Bus("test-sensing").start()
    sensors = Sensors(bus, Clock(bus, "wall"))
    try:
        with pytest.raises(SensingError, match="tool frame.*robot_state"):
            sensors.snapshot(("tool_xyz",), "left", None)
    finally:
        sensors.close()
        bus.close()
