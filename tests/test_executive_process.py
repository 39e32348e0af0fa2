"""The executive as a process, driven by the CLI: run, run one node, stop, step, trigger."""
from __future__ import annotations

import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from lcmtypes import executive_command_t, executive_status_t
from rosco.bus import Bus
from tests.support import wait_for

BEHAVIOR = """
format: 1
name: chores
start: nap
states:
  nap: {block: sleep, params: {seconds: 0.2}, transitions: {succeeded: wait, aborted: aborted}}
  wait: {block: trigger, params: {name: go, timeout: 20}, transitions: {succeeded: hello, aborted: aborted, timed_out: aborted}}
  hello: {block: speak, params: {text: "all done", wav_file: all_done.wav}, transitions: {succeeded: succeeded, aborted: aborted}}
"""
LONG = """
format: 1
name: long
start: nap
states:
  nap: {block: sleep, params: {seconds: 60}, transitions: {succeeded: succeeded, aborted: aborted}}
"""


def rosco(*args: str, **kwargs) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "rosco.cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kwargs)


def statuses_once_active(bus: Bus, node: str) -> list[executive_status_t]:
    """Every executive status heard from now on, returned once the run is in `node`."""
    statuses: list[executive_status_t] = []
    bus.subscribe("executive/status", executive_status_t, statuses.append)
    assert wait_for(lambda: statuses and statuses[-1].active_path == node, 20)
    return statuses


@pytest.fixture(autouse=True)
def behaviors_here(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """The executive and `rosco run` read behaviors from the test's folder (executive.confine)."""
    monkeypatch.setenv("ROSCO_BEHAVIOR_PATH", str(tmp_path))


def write(tmp_path: Path, text: str, name: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_run_prints_each_node_waits_for_its_trigger_and_exits_0(processes, tmp_path):
    processes.python("-m", "executive")
    run = rosco("run", str(write(tmp_path, BEHAVIOR, "chores.yaml")))
    with Bus("trigger-test") as bus:
        statuses_once_active(bus, "wait")
    assert subprocess.run([sys.executable, "-m", "rosco.cli", "trigger", "go"], timeout=20).returncode == 0
    out, err = run.communicate(timeout=30)
    assert run.returncode == 0, out + err
    assert "  > nap (sleep)" in out and "  < wait -> succeeded" in out
    assert "chores: succeeded" in out


def test_an_invalid_behavior_is_refused_before_anything_runs(processes, tmp_path):
    bad = write(tmp_path, LONG.replace("seconds: 60", "seconds: -1"), "bad.yaml")
    done = subprocess.run([sys.executable, "-m", "rosco.cli", "run", str(bad)], capture_output=True, text=True,
                          timeout=30)
    assert done.returncode == 2
    assert f"{bad}:6: state 'nap': field 'params.seconds'" in done.stderr and "Traceback" not in done.stderr


def test_stop_preempts_the_active_node_at_once(processes, tmp_path):
    processes.python("-m", "executive")
    run = rosco("run", str(write(tmp_path, LONG, "long.yaml")))
    with Bus("stop-test") as bus:
        statuses = statuses_once_active(bus, "nap")
        stop = executive_command_t()
        stop.command = "stop"
        bus.publish("executive/command", stop)
        # How fast: `rosco bench executive` (stop_ms_p50, target 100 ms); here: that it happens.
        assert wait_for(lambda: any(m.nodes and m.nodes[0].outcome == "preempted" for m in statuses), 5)
    out, _ = run.communicate(timeout=20)
    assert run.returncode == 3 and "long: preempted" in out


def test_rosco_stop_says_what_it_stopped_and_fails_when_nothing_answers(processes, tmp_path):
    """Regression (issue 13): `rosco stop` printed nothing and exited 0 with no executive."""
    def stop() -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "rosco.cli", "stop"], capture_output=True, text=True, timeout=40)

    alone = stop()
    assert alone.returncode == 2 and "no executive answered" in alone.stderr and "Traceback" not in alone.stderr
    processes.python("-m", "executive")
    with Bus("stop-cli-test") as bus:
        run = rosco("run", str(write(tmp_path, LONG, "long.yaml")))
        statuses_once_active(bus, "nap")
        stopped = stop()
        assert stopped.returncode == 0, stopped.stdout + stopped.stderr
        assert stopped.stdout.strip() == "stopped long at nap: preempted"
        run.communicate(timeout=20)
        idle = stop()
    assert idle.returncode == 2 and "nothing to stop: the executive is idle (its last run, long, ended preempted)" \
        in idle.stderr


def test_one_node_runs_alone_and_step_mode_waits_for_steps(processes, tmp_path):
    processes.python("-m", "executive")
    path = write(tmp_path, BEHAVIOR, "chores.yaml")
    single = subprocess.run([sys.executable, "-m", "rosco.cli", "run", str(path), "--node", "nap"],
                            capture_output=True, text=True, timeout=30)
    assert single.returncode == 0, single.stdout + single.stderr
    assert "  > nap (sleep)" in single.stdout and "wait" not in single.stdout
    took = re.search(r"  < nap -> succeeded \((\d+\.\d) s\)", single.stdout)
    assert took and float(took.group(1)) >= 0.2, single.stdout     # regression: it said 0.0 s
    stepped = rosco("run", str(path), "--step")
    with Bus("step-test") as bus:
        statuses = statuses_once_active(bus, "nap")
        time.sleep(0.5)  # without a step, the 0.2 s nap must not have run
        assert statuses[-1].nodes[0].outcome == ""
        subprocess.run([sys.executable, "-m", "rosco.cli", "step"], timeout=20)
        assert wait_for(lambda: statuses[-1].active_path == "wait", 10)
        subprocess.run([sys.executable, "-m", "rosco.cli", "continue"], timeout=20)
        subprocess.run([sys.executable, "-m", "rosco.cli", "trigger"], timeout=20)
    out, err = stepped.communicate(timeout=30)
    assert stepped.returncode == 0, out + err
    # Regression (issue 13): step mode printed `> nap` before the node started, and its time
    # included the 0.5 s it waited for the step.
    waits, starts = out.index("  . nap (sleep) waits for `rosco step`"), out.index("  > nap (sleep)")
    assert waits < starts, out
    napped = re.search(r"  < nap -> succeeded \((\d+\.\d) s\)", out)
    assert napped and 0.2 <= float(napped.group(1)) < 0.45, out


def test_ctrl_c_on_rosco_run_stops_the_run_and_still_reports_preempted(processes, tmp_path):
    processes.python("-m", "executive")
    run = rosco("run", str(write(tmp_path, LONG, "long.yaml")))
    with Bus("ctrl-c-test") as bus:
        statuses_once_active(bus, "nap")
        run.send_signal(signal.SIGINT)
        out, err = run.communicate(timeout=20)
    assert run.returncode == 3, out + err
    assert "stopping the run" in err and "  < nap -> preempted" in out and "long: preempted" in out
    assert out.count("  > nap (sleep)") == 1 and "Traceback" not in err
