"""`rosco demo` (the light switch on its deployment) and `rosco bench`, run the way a user runs them."""
from __future__ import annotations

import json
import re
import subprocess
import sys


def rosco(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "rosco.cli", *args], capture_output=True,
                          text=True, timeout=timeout)


def test_demo_flips_the_living_room_light_and_shuts_down_cleanly():
    done = rosco("demo", timeout=400)
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-4000:]
    assert re.search(r"executive\s+\d+\s+running", done.stdout)
    assert "before: switch 'living_light' on, living_room light on" in done.stdout
    for node in ("situate/drive_there", "situate/look", "raise_torso", "swipe", "tuck_arms"):
        assert f"  > {node} (" in done.stdout and f"  < {node} -> succeeded" in done.stdout
    assert "light_switch: succeeded" in done.stdout
    assert "after: switch 'living_light' off, living_room light off" in done.stdout
    assert "clean shutdown: launcher exited 0" in done.stdout
    assert done.stdout.rstrip().endswith("demo: the living_room light went on -> off")


def test_action_latency_benchmark_prints_one_json_object():
    done = rosco("bench", "action-latency", "--json", "-n", "200")
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    assert result["n"] == 200
    for key in ("raw_lcm_rtt_us_p50", "raw_lcm_rtt_us_p99", "action_rtt_us_p50", "action_rtt_us_p99",
                "threaded_action_rtt_us_p50", "threaded_action_rtt_us_p99"):
        assert result[key] > 0
    assert result["raw_lcm_rtt_us_p50"] <= result["raw_lcm_rtt_us_p99"]


def test_sim_benchmark_splits_the_bridges_time_into_physics_sensors_and_the_rest():
    done = rosco("bench", "sim", "--json", "-n", "1")
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    assert result["raw_pybullet_rtf"] > 0 and result["bridge_rtf"] > 0
    parts = [result[key] for key in ("physics_ms", "sensors_lcm_ms", "tick_ms")]
    assert min(parts) > 0
    # The parts are the whole run: wall time per sim second is 1000 ms / real-time factor.
    assert abs(sum(parts) - 1000.0 / result["bridge_rtf"]) < 0.01 * sum(parts) + 0.2
    assert result["rgbd_640_bytes"] > 0 and result["hires_bytes"] > 0


def test_bench_without_a_name_lists_the_benchmarks_and_an_unknown_one_is_an_error():
    listing = rosco("bench")
    assert listing.returncode == 0 and "action-latency" in listing.stdout
    unknown = rosco("bench", "nope")
    assert unknown.returncode == 2
    assert "no benchmark named 'nope'" in unknown.stderr and "Traceback" not in unknown.stderr


def test_demo_gui_without_a_display_says_so_before_starting_anything(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    done = rosco("demo", "--gui", timeout=60)
    assert done.returncode == 2
    assert "needs a display, and DISPLAY is not set" in done.stderr and "Traceback" not in done.stderr
    assert "launching" not in done.stdout


def test_executive_benchmark_reports_transitions_load_and_stop_latency():
    done = rosco("bench", "executive", "--json", "-n", "50", timeout=180)
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    assert result["nodes"] == 50 and result["outcome"] == "succeeded"
    assert 0 < result["raw_transitions_us_p50"] < result["transition_us_p50"]
    assert 0 < result["stop_ms_p50"] <= result["stop_ms_max"]
