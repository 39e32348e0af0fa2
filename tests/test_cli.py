"""The `rosco` command: each part registers its commands; a command loads only its own part."""
from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from importlib.metadata import entry_points
from pathlib import Path

import psutil

from rosco.cli import COMMAND_GROUP, build_parser

PROBE = ("import sys; from rosco.cli import build_parser; build_parser({argv!r}); "
         "print(sorted({{m.split('.')[0] for m in sys.modules}} & {{'executive', 'services', 'benchmarks', 'app'}}))")


def loaded_parts(argv: list[str]) -> str:
    done = subprocess.run([sys.executable, "-c", PROBE.format(argv=argv)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


REPO = Path(__file__).resolve().parents[1]


def test_a_terminated_command_stops_the_set_it_launched(tmp_path: Path):
    """Regression: `rosco run --launch` (and bench, experiment) stopped with SIGTERM died at once
    and left its launched set running: the launcher has a session of its own."""
    proc = subprocess.Popen([sys.executable, "-m", "rosco.cli", "run", "behaviors/wave_hello.yaml",
                             "--launch", "default"], cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env={**os.environ, "ROSCO_HOME": str(tmp_path)})
    launched: list[psutil.Process] = []
    try:
        deadline = time.monotonic() + 120
        while len(launched) < 3 and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.2)
            launched = psutil.Process(proc.pid).children(recursive=True)
        assert len(launched) >= 3, f"no set came up: {proc.communicate()[1][-2000:]}"
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=60) == 130
        _, alive = psutil.wait_procs(launched, timeout=30)
        assert not alive, f"left running: {[p.cmdline()[-3:] for p in alive]}"
    finally:
        if proc.poll() is None:
            proc.kill()
        for leftover in launched:
            with contextlib.suppress(psutil.NoSuchProcess):
                leftover.kill()
        proc.communicate()


def test_every_entry_names_a_command_its_module_adds():
    parser_commands = set(build_parser([])._subparsers._group_actions[0].choices)
    assert {entry.name for entry in entry_points(group=COMMAND_GROUP)} == parser_commands


def test_a_backbone_command_loads_no_part_above_the_backbone():
    assert loaded_parts(["channels", "--json"]) == "[]"
    assert loaded_parts(["validate", "x.yaml"]) == "['executive']"
    assert loaded_parts(["--help"]) == "['app', 'benchmarks', 'executive', 'services']"


def rosco(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "rosco.cli", *args], capture_output=True, text=True, timeout=60)


def test_rosco_blocks_name_shows_one_block_with_its_joints_in_order_and_their_limits():
    shown = rosco("blocks", "joint_sequence")
    assert shown.returncode == 0, shown.stderr
    lines = shown.stdout.splitlines()
    assert lines[0].startswith("joint_sequence: Moves one or both arms") and lines[1] == \
        "outcomes: succeeded, aborted, preempted"
    assert "  key_frames: list of key frames, required - the key frames" in lines
    assert "    each key frame has:" in lines
    right = lines.index(next(line for line in lines if line.startswith("      right: 7 angles [deg]")))
    assert [line.split()[:2] for line in lines[right + 2:right + 9]] == [
        [str(n), j] for n, j in enumerate(["r_shoulder_pan_joint", "r_shoulder_lift_joint", "r_upper_arm_roll_joint",
                                           "r_elbow_flex_joint", "r_forearm_roll_joint", "r_wrist_flex_joint",
                                           "r_wrist_roll_joint"], start=1)]
    assert lines[right + 5].split()[2] == "-133°..0°" and lines[right + 8].split()[2] == "continuous"
    assert "      time: float [s], 0.1..120, default 3.0 - seconds from the previous key frame" in lines


def test_rosco_blocks_tuck_shows_the_presets_it_moves_to():
    lines = rosco("blocks", "tuck").stdout.splitlines()
    assert "poses it moves to (pr2_description's presets):" in lines
    header = next(line for line in lines if "left: true" in line)
    assert header.split()[-4:] == ["left:", "true", "left:", "false"]
    elbow = next(line for line in lines if "l_elbow_flex_joint" in line).split()
    assert elbow[2:] == ["-133°..0°", "-96.5°", "-117.5°"]   # tucked, untucked: -1.683, -2.05 rad


def test_rosco_blocks_says_which_block_was_meant():
    wrong = rosco("blocks", "joint_sequnce")
    assert (wrong.returncode, wrong.stdout) == (2, "")
    assert wrong.stderr == "rosco blocks: error: unknown block 'joint_sequnce'; did you mean 'joint_sequence'?\n"
    assert "see `rosco blocks` for the list" in rosco("blocks", "xyzzy").stderr
    listed = rosco("blocks").stdout
    assert "      each key frame: right: 7 angles [deg], r_shoulder_pan_joint .. r_wrist_roll_joint" in listed
