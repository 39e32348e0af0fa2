"""The bump detector against the arm's own motion: free waves fire nothing, a knock fires.

Runs `rosco bench tactile` (its own set: sim bridge, arm and gripper services, in a home with a
wall beside the reaching hand). Before the servos streamed their targets and the arm's
trajectories were jerk-limited, a plain wave read 13-30 m/s^2 through the bump filter and
`gripper_event` ended `detected_event` with nothing touched.
"""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest

from pr2_description import ACCELEROMETER_FRAMES, ARM_JOINTS, TUCK_PRESETS, configuration, model
from services.gripper.own_motion import CommandedMotion


@pytest.mark.long      # 2+ min at real time; under CPU load the arm's stream stutters and really shakes the hand
@pytest.mark.timeout(600)
def test_twenty_free_waves_fire_no_bump_and_every_knock_on_the_wall_does():
    done = subprocess.run([sys.executable, "-m", "rosco.cli", "bench", "tactile", "--json", "-n", "20"],
                          capture_output=True, text=True, timeout=580)
    assert done.returncode == 0, done.stderr[-4000:]
    result = json.loads(done.stdout)
    assert result["waves"] == 20 and result["wave_s_total"] > 20
    assert result["false_events"] == 0, result
    assert result["free_motion_bump_peak_mps2"] < result["bump_threshold_mps2"], result
    assert result["bumps_detected"] == result["bumps"] >= 3, result
    assert result["bump_detect_ms_p50"] <= 100, result


def test_the_commanded_motion_predicts_the_palm_acceleration_pinocchio_computes():
    """A constant joint acceleration streamed at 100 Hz: the prediction is the palm's classical
    acceleration (palm frame) of that motion, and nothing once the stream stops."""
    motion, arm = CommandedMotion(), ARM_JOINTS["right"]
    rest = {**TUCK_PRESETS["l_arm_tucked"], **TUCK_PRESETS["r_arm_untucked"]}
    motion.on_joint_states(list(rest), list(rest.values()))
    q0 = np.array([rest[n] for n in arm])
    qdd = np.array([2.0, -1.5, 1.0, 2.0, 0.0, -1.0, 0.0])
    for k in range(30):
        t = k * 0.01
        motion.on_command(100.0 + t, arm, list(q0 + 0.5 * qdd * t * t), list(qdd * t))
    m = model()
    data = m.createData()
    t = 0.25
    moved = dict(zip(arm, q0 + 0.5 * qdd * t * t))
    q, v = configuration({**rest, **moved}, dict(zip(arm, qdd * t)))
    _, a = configuration({}, dict(zip(arm, qdd)))
    pin.forwardKinematics(m, data, q, v, a)
    frame = m.getFrameId(ACCELEROMETER_FRAMES["right"])
    pin.updateFramePlacements(m, data)
    expected = data.oMf[frame].rotation.T @ pin.getFrameClassicalAcceleration(
        m, data, frame, pin.LOCAL_WORLD_ALIGNED).linear
    predicted = motion.predicted("right", 100.0 + t - 0.005)   # a difference over [t - 0.01, t]
    assert np.linalg.norm(expected) > 1.0
    assert np.linalg.norm(predicted - expected) < 0.05 * np.linalg.norm(expected), (predicted, expected)
    assert np.allclose(motion.predicted("left", 100.0 + t), 0.0)      # the left arm was not commanded
    assert np.allclose(motion.predicted("right", 100.0 + 0.29 + 0.2), 0.0)   # the stream stopped
