"""`rosco bench control` with one sample of each measurement, run the way a user runs it."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from sim_bridge.base import STOP_DECEL_MPS2

KEYS = ("halt_ms_p50", "cartesian_line_error_mm_p95", "nav_goal_error_cm_p50", "refined_goal_error_cm_p50",
        "base_halt_ms_p50")


@pytest.mark.long      # 25 s for one benchmark's JSON; the arm tests measure the same control
def test_control_benchmark_prints_sane_figures_as_one_json_object():
    done = subprocess.run([sys.executable, "-m", "rosco.cli", "bench", "control", "--json", "-n", "1"],
                          capture_output=True, text=True, timeout=400)
    assert done.returncode == 0, done.stderr[-4000:]
    result = json.loads(done.stdout)
    assert result["benchmark"] == "control" and result["samples"] == 1
    assert all(isinstance(result[key], float) and result[key] > 0 for key in KEYS), result
    assert result["nav_failed"] == 0 and result["refined_failed"] == 0, result
    # Loose bounds: one sample on a loaded machine; the contract's figures are the benchmark's own
    # `targets_met` at its default sample counts.
    assert result["halt_ms_p50"] < 300
    assert result["cartesian_line_error_mm_p95"] < 20
    assert result["nav_goal_error_cm_p50"] < 5 and result["refined_goal_error_cm_p50"] < 1
    assert result["base_halt_ms_p50"] < 1e3 * (0.25 + result["base_halt_from_mps_p50"] / STOP_DECEL_MPS2)
