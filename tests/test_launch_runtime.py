"""The launcher with real processes over real udpm: respawn, required, shutdown, output, ps."""
from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import psutil

from lcmtypes import process_status_t

from rosco.launch.handle import launched
from tests.support import REPO, wait_for


def launch_file(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "set.yaml"
    path.write_text(textwrap.dedent(text).lstrip("\n"))
    return path


def python_cmd(code: str) -> str:
    """A `cmd` running Python code with this interpreter (JSON is valid YAML)."""
    return json.dumps([sys.executable, "-c", textwrap.dedent(code)])


def alive(pid: int) -> bool:
    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def pids(status: process_status_t) -> dict[str, int]:
    return {p.name: p.pid for p in status.processes}


def test_crashing_child_is_respawned_up_to_max(tmp_path: Path) -> None:
    path = launch_file(tmp_path, """
        name: respawn-test
        processes:
          - name: steady
            cmd: [sleep, "1000"]
          - name: crasher
            cmd: [sh, -c, "echo crashing; exit 1"]
            respawn: true
            respawn_delay: 0.2
            max_respawns: 2
        """)
    seen_restarts: set[int] = set()

    def crasher_gave_up(status: process_status_t) -> bool:
        crasher = next(p for p in status.processes if p.name == "crasher")
        seen_restarts.add(crasher.restarts)
        return crasher.state == "exited"

    with launched(path, wait_running=False) as handle:
        assert handle.wait_until(crasher_gave_up, timeout=15), handle.tail()
        crasher = handle.process("crasher")
        assert (crasher.restarts, crasher.exit_code, crasher.pid) == (2, 1, 0)
        assert {1, 2} <= seen_restarts
        assert handle.process("steady").state in ("starting", "running")
        assert handle.proc.poll() is None  # the rest of the set keeps running
        # The status can come before the launcher's last line is read from its pipe (a race
        # that failed a full run on 2026-12-20): wait for the line.
        assert wait_for(lambda: "not restarting" in handle.output(), 10), handle.output()
        out = handle.output()
    assert out.count("[crasher] crashing") == 3
    assert "'crasher' exited with code 1; restarting in 0.2 s (restart 1 of 2)" in out
    assert "not restarting: it reached max_respawns=2" in out


def test_required_process_exit_stops_the_set(tmp_path: Path) -> None:
    trigger = tmp_path / "exit-now"
    boss = python_cmd(f"""
        import os, time
        while not os.path.exists({str(trigger)!r}):
            time.sleep(0.05)
        raise SystemExit(3)
        """)
    path = launch_file(tmp_path, f"""
        name: required-test
        processes:
          - name: steady
            cmd: [sleep, "1000"]
          - name: boss
            required: true
            cmd: {boss}
        """)
    with launched(path) as handle:
        running = pids(handle.status)
        trigger.touch()
        assert handle.wait(timeout=15) == 1, handle.tail()
        assert not alive(running["steady"]) and not alive(running["boss"])
        assert "required process 'boss' exited with code 3; stopping launch set 'required-test'" \
            in handle.output()


def test_sigint_stops_everything_escalating_to_sigterm_and_sigkill(tmp_path: Path) -> None:
    ignoring = """
        import signal, time
        for name in {signals}:
            signal.signal(getattr(signal, name), signal.SIG_IGN)
        print("ready", flush=True)
        time.sleep(1000)
        """
    path = launch_file(tmp_path, f"""
        name: shutdown-test
        shutdown_timeout: 1
        processes:
          - name: polite
            cmd: [sleep, "1000"]
          - name: stubborn
            cmd: {python_cmd(ignoring.format(signals=["SIGINT"]))}
          - name: deaf
            cmd: {python_cmd(ignoring.format(signals=["SIGINT", "SIGTERM"]))}
          - name: forker
            cmd: sh -c "sleep 1000 & wait"
        """)
    with launched(path) as handle:
        assert wait_for(lambda: handle.output().count("] ready") == 2, timeout=10), handle.tail()
        running = pids(handle.status)
        forker = psutil.Process(running["forker"])
        assert wait_for(lambda: forker.children(), timeout=5)
        grandchild = forker.children()[0].pid
        start = time.monotonic()
        os.kill(handle.pid, signal.SIGINT)
        code = handle.wait(timeout=15)
        elapsed = time.monotonic() - start
        out = handle.output()
    assert code == 0, out
    assert elapsed < 1 + 2 + 2 + 2, elapsed  # shutdown_timeout + TERM grace + KILL grace + slack
    assert "sending SIGTERM" in out and "sending SIGKILL" in out
    leftovers = [pid for pid in [*running.values(), grandchild] if alive(pid)]
    assert leftovers == []


def test_children_die_with_a_killed_launcher(tmp_path: Path) -> None:
    path = launch_file(tmp_path, """
        name: orphan-test
        processes:
          - name: sleeper
            cmd: [sleep, "1000"]
        """)
    with launched(path) as handle:
        sleeper = handle.process("sleeper").pid
        os.kill(handle.pid, signal.SIGKILL)  # the launcher only; its child is in its own group
        assert handle.wait(timeout=5) == -signal.SIGKILL
        assert wait_for(lambda: not alive(sleeper), timeout=5)


def test_output_is_prefixed_and_logged_raw(tmp_path: Path, lcm_url: str) -> None:
    talker = python_cmd("""
        import os, sys, time
        print("hello from talker", os.environ["GREETING"])
        print("url", os.environ["LCM_DEFAULT_URL"])
        print("oops", file=sys.stderr)
        time.sleep(1000)
        """)
    path = launch_file(tmp_path, f"""
        name: output-test
        processes:
          - name: talker
            env: {{GREETING: hi}}
            cmd: {talker}
          - name: zen
            module: this
        """)
    with launched(path, wait_running=False) as handle:
        assert handle.wait_until(lambda s: [p.state for p in s.processes] == ["running", "exited"],
                                 timeout=15), handle.tail()
        assert wait_for(lambda: "[talker] oops" in handle.output(), timeout=5)
        log_dir = handle.log_dir
        out = handle.output()
    assert log_dir is not None and log_dir.parent == tmp_path / "rosco_home" / "logs"
    assert re.fullmatch(r"output-test-\d{8}-\d{6}", log_dir.name)
    assert f"launch: logs in {log_dir}" in out
    assert "[talker] hello from talker hi\n" in out
    assert f"[talker] url {lcm_url}\n" in out
    assert "[zen] The Zen of Python, by Tim Peters\n" in out
    talker_log = (log_dir / "talker.log").read_text()
    assert talker_log.startswith("hello from talker hi\n") and "oops\n" in talker_log
    assert "[talker]" not in talker_log
    assert "Beautiful is better than ugly." in (log_dir / "zen.log").read_text()


def test_ps_lists_the_running_set(tmp_path: Path) -> None:
    path = launch_file(tmp_path, """
        name: ps-test
        processes:
          - name: alpha
            cmd: [sleep, "1000"]
          - name: beta
            cmd: [sleep, "1000"]
            respawn: true
        """)
    ps = [sys.executable, "-m", "rosco.launch", "ps", "--timeout", "5"]
    with launched(path, log_dir=tmp_path / "logs") as handle:
        running = pids(handle.status)
        table = subprocess.run(ps, capture_output=True, text=True, timeout=20, cwd=REPO)
        as_json = subprocess.run([*ps, "--json"], capture_output=True, text=True, timeout=20,
                                 cwd=REPO)
    assert table.returncode == 0, table.stderr
    lines = table.stdout.splitlines()
    assert "launch set 'ps-test'" in lines[0] and f"launcher pid {handle.pid}" in lines[0]
    assert f"logs {tmp_path / 'logs'}" in lines[0]
    assert lines[1].split() == ["NAME", "PID", "STATE", "RESTARTS", "UPTIME", "REQUIRED"]
    for name, line in zip(("alpha", "beta"), lines[2:4]):
        cells = line.split()
        assert cells[:4] == [name, str(running[name]), "running", "0"] and cells[5] == "no"
    launchers = json.loads(as_json.stdout)
    assert [p["name"] for p in launchers[0]["processes"]] == ["alpha", "beta"]
    assert launchers[0]["processes"][1]["respawn"] is True
    assert launchers[0]["launcher_pid"] == handle.pid


def test_ps_without_a_launcher_says_so() -> None:
    result = subprocess.run([sys.executable, "-m", "rosco.launch", "ps", "--timeout", "0.3"],
                            capture_output=True, text=True, timeout=20, cwd=REPO)
    assert result.returncode == 1
    assert result.stdout == ""
    assert len(result.stderr.splitlines()) == 1 and "no launcher heard" in result.stderr
