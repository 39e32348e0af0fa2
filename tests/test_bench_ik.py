"""`rosco bench ik`: the arm's IK reaches random reachable poses and level wall-facing ones."""
from __future__ import annotations

import json
import subprocess
import sys


def test_ik_benchmark_reaches_what_forward_kinematics_says_is_reachable():
    done = subprocess.run([sys.executable, "-m", "rosco.cli", "bench", "ik", "--json", "-n", "40"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-4000:]
    result = json.loads(done.stdout)
    assert result["benchmark"] == "ik" and result["samples_per_arm"] == 40
    # 80 random poses: the target is 0.99 at 500 per arm; one miss in 80 is allowed here.
    assert result["ik_success"] >= 79 / 80, result
    assert result["wall_pose_success"] == 1.0, result["wall_poses_failed"]
    assert result["wall_poses"] == 48
    assert 0 < result["ik_ms_p50"] <= result["ik_ms_p95"]
