"""A behavior file is user input: each class of bad file gets one clear line naming the file,
the state (its path in the hierarchy) and the field, and what to do; `rosco validate` and
`rosco run` exit with 2, print no traceback, send nothing to the executive and write nothing.
`rosco blocks --schema` prints the JSON Schema of the very models that validate."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time
import tracemalloc
from dataclasses import dataclass
from pathlib import Path

import pytest

from executive.behavior import BehaviorError, load_behavior
from executive.params import UNITS, Param
from executive.schema import behavior_schema, models, product_blocks
from executive.service import COMMAND_CHANNEL
from lcmtypes import executive_command_t
from pr2_description import ARM_JOINTS, HEAD_JOINTS, TORSO_JOINT, joint_limits
from rosco.bus import Bus
from rosco.cli import main
from rosco.yamlfile import load

REPO = Path(__file__).resolve().parents[1]
SHIPPED = sorted((REPO / "behaviors").rglob("*.yaml"))
WIRED = "transitions: {succeeded: succeeded, aborted: aborted}"


@dataclass(frozen=True)
class Case:
    """A bad behavior file and the one line it must get (`{file}` is its path)."""

    name: str
    content: bytes
    expected: str


def behavior(*states: str, head: str = "") -> bytes:
    """A behavior file whose states (YAML lines under `states:`) start on line 5 (6 with `head`)."""
    return (f"format: 1\nname: bad\n{head}start: {states[0].split(':')[0].strip()}\nstates:\n"
            + "".join(f"{s}\n" for s in states)).encode()


def in_container(*lines: str) -> bytes:
    """States inside gripper_event 'watch'; the first inner state is on line 11."""
    return behavior("  watch:", "    block: gripper_event",
                    "    transitions: {succeeded: succeeded, aborted: aborted, detected_event: aborted}",
                    "    machine:", f"      start: {lines[0].split(':')[0].strip()}", "      states:",
                    *(f"        {line}" for line in lines))


def billion_laughs() -> bytes:
    lines = ["format: 1", "name: lol", 'a0: &a0 ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    lines += [f"a{i}: &a{i} [" + ",".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, 10)]
    lines += ["start: a", "states: {a: {block: sleep, params: {seconds: *a9}, " + WIRED + "}}"]
    return "\n".join(lines).encode()


def three_megabytes() -> bytes:
    """A valid behavior of 40,000 states, padded with a comment to 3 MB."""
    text = "format: 1\nname: big\nstart: s0\nstates:\n" + "".join(
        f"  s{i}: {{block: sleep, {WIRED}}}\n" for i in range(40_000))
    return (text + "#" * (3 * 2**20 - len(text) - 1) + "\n").encode()


KEY_FRAMES = "    params:\n      key_frames:\n"
CASES = [
    Case("duplicate_state", in_container(f"wait: {{block: sleep, {WIRED}}}", f"wait: {{block: sleep, {WIRED}}}"),
         "{file}:12: state 'watch/wait': two states of one machine have this name (lines 11 and 12); rename one"),
    Case("duplicate_parameter", in_container("wait:", "  block: sleep", "  params:", "    seconds: 1",
                                             "    seconds: 2", f"  {WIRED}"),
         "{file}:15: state 'watch/wait': field 'params.seconds': given twice (lines 14 and 15); keep only one"),
    Case("not_utf8", "format: 1\nname: café\n".encode("latin-1"),
         "{file}:2: byte 0xe9 at byte offset 19 is not UTF-8; save the file as UTF-8"),
    Case("binary", b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\x00\x00",
         "{file}:3: a NUL byte at byte offset 8: this is a binary file, not YAML text; give the path of a YAML "
         "text file"),
    Case("empty", b"", "{file}:1: the file is empty; write a behavior: a mapping with format, name, start, "
                       "outcomes and states"),
    Case("list_top_level", b"- format: 1\n- name: bad\n",
         "{file}:1: the top level is a list, not a mapping; write a behavior: a mapping with format, name, start, "
         "outcomes and states"),
    Case("elbow_beyond_its_limit", in_container(
        "wave:", "  block: joint_sequence", "  params:", "    key_frames:",
        "      - {right: [-30, -20, -90, -90, 0, -20, 0], time: 2.0}",
        "      - {right: [-30, -20, -90, 90, 0, -20, 0], time: 1.0}", f"  {WIRED}"),
         "{file}:16: state 'watch/wave': field 'params.key_frames[2].right[4]': key frame 2: r_elbow_flex_joint 90° "
         "is outside its limits -133°..0° (pr2.urdf)"),
    Case("six_angle_key_frame", behavior("  wave:", "    block: joint_sequence", KEY_FRAMES.rstrip("\n"),
                                         "        - {left: [10, 0, 0, -90, 0, -20], time: 2.0}", f"    {WIRED}"),
         "{file}:9: state 'wave': field 'params.key_frames[1].left': key frame 1: 6 angles for the left arm, which "
         "has 7 joints: l_shoulder_pan_joint, l_shoulder_lift_joint, l_upper_arm_roll_joint, l_elbow_flex_joint, "
         "l_forearm_roll_joint, l_wrist_flex_joint, l_wrist_roll_joint; give one angle in deg for each, in this order"),
    Case("safe_move_beyond_a_limit", behavior("  reach:", "    block: safe_move",
                                              "    params: {left: [140, 0, 0, -90, 0, -20, 0]}", f"    {WIRED}"),
         "{file}:7: state 'reach': field 'params.left[1]': l_shoulder_pan_joint 140° is outside its limits "
         "-40.94°..130.94° (pr2.urdf)"),
    Case("head_beyond_its_tilt", behavior("  look:", "    block: move_head",
                                          "    params: {key_frames: [{pan: 30, tilt: 85}]}", f"    {WIRED}"),
         "{file}:7: state 'look': field 'params.key_frames[1].tilt': key frame 1: head_tilt_joint 85° is outside its "
         "limits -26.99°..79.99° (pr2.urdf)"),
    Case("torso_beyond_its_travel", behavior("  lift:", "    block: spine", "    params: {height: 35}", f"    {WIRED}"),
         "{file}:7: state 'lift': field 'params.height': torso_lift_joint 35 cm is outside its limits 0..33 cm "
         "(pr2.urdf)"),
    Case("duplicate_in_a_key_frame", behavior("  wave:", "    block: joint_sequence", KEY_FRAMES.rstrip("\n"),
                                              "        - {right: [-30, -20, -90, -90, 0, -20, 0]}",
                                              "        - {right: [-30, -20, -90, -90, 0, -20, 0], time: 1,",
                                              "           time: 2}", f"    {WIRED}"),
         "{file}:11: state 'wave': field 'params.key_frames[2].time': given twice (lines 10 and 11); keep only one"),
    Case("nan", in_container(f"nap: {{block: sleep, params: {{seconds: .nan}}, {WIRED}}}"),
         "{file}:11: state 'watch/nap': field 'params.seconds': must be a finite number in s, got .nan"),
    Case("inf", behavior("  wave:", "    block: joint_sequence", KEY_FRAMES.rstrip("\n"),
                         "        - {right: [-30, -20, -90, -90, 0, -20, .inf]}", f"    {WIRED}"),
         "{file}:9: state 'wave': field 'params.key_frames[1].right[7]': key frame 1: must be a finite number in "
         "deg, got .inf"),
    Case("three_megabytes", three_megabytes(),
         "{file}:1: the file is 3.0 MB, more than the 2 MB a YAML file may have; split it, or keep bulk data in "
         "another format"),
    Case("ten_thousand_deep", b"format: 1\nname: deep\nstart: a\nstates: " + b"[" * 10_000 + b"]" * 10_000,
         "{file}:4: nesting is deeper than 64 levels; flatten the data"),
    Case("billion_laughs", billion_laughs(),
         "{file}:8: aliases expand the document by more than 100,000 nodes ('*a4' alone is 66,430): an alias "
         "bomb? write the data out or use fewer aliases"),
]
HOSTILE = ("three_megabytes", "ten_thousand_deep", "billion_laughs")


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Every case's file, written once."""
    folder = tmp_path_factory.mktemp("bad_behaviors")
    for case in CASES:
        (folder / f"{case.name}.yaml").write_bytes(case.content)
    return folder


def message(case: Case, folder: Path) -> str:
    return case.expected.format(file=folder / f"{case.name}.yaml")


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.name)
def test_each_bad_file_gets_one_line_naming_file_state_and_field(case: Case, folder: Path):
    started = time.monotonic()
    tracemalloc.start()
    try:
        with pytest.raises(BehaviorError) as err:
            load_behavior(folder / f"{case.name}.yaml")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert err.value.problems == [message(case, folder)]
    if case.name in HOSTILE:   # refused at once, in bounded memory
        assert time.monotonic() - started < 1.0 and peak < 64 * 2**20, (time.monotonic() - started, peak)


@pytest.fixture(scope="module")
def validated(folder: Path) -> subprocess.CompletedProcess:
    """One `rosco validate` of every case's file."""
    files = [str(folder / f"{case.name}.yaml") for case in CASES]
    return subprocess.run([sys.executable, "-m", "rosco.cli", "validate", *files], check=False, capture_output=True,
                          text=True, timeout=120, cwd=REPO)


def test_rosco_validate_says_each_files_problem_in_one_line_and_exits_2(validated: subprocess.CompletedProcess,
                                                                       folder: Path):
    assert validated.returncode == 2 and validated.stdout == ""
    assert "Traceback" not in validated.stderr
    assert validated.stderr.splitlines() == [message(case, folder) for case in CASES]


def tree(folder: Path) -> list[tuple[str, int]]:
    return sorted((str(p.relative_to(folder)), p.stat().st_size if p.is_file() else -1) for p in folder.rglob("*"))


def test_rosco_run_refuses_before_anything_is_sent_or_written(folder: Path, monkeypatch: pytest.MonkeyPatch,
                                                             capsys: pytest.CaptureFixture):
    """In process, so the bus is heard: not one command reaches the executive's channel."""
    monkeypatch.setenv("ROSCO_BEHAVIOR_PATH", str(folder))   # a folder the executive runs files from
    home = Path(os.environ["ROSCO_HOME"])
    home.mkdir(parents=True, exist_ok=True)
    before = tree(home), tree(folder)
    heard: list[executive_command_t] = []
    with Bus("run-refusal-test") as bus:
        bus.subscribe(COMMAND_CHANNEL, executive_command_t, heard.append)
        for case in CASES:
            assert main(["run", str(folder / f"{case.name}.yaml")]) == 2, case.name
            out, err = capsys.readouterr()
            assert out == "" and err == f"rosco run: error: {message(case, folder)}\n", case.name
        time.sleep(0.3)
    assert heard == []
    assert (tree(home), tree(folder)) == before


def test_the_rosco_command_refuses_to_run_a_bad_file_without_a_traceback(folder: Path):
    case = next(c for c in CASES if c.name == "elbow_beyond_its_limit")
    done = subprocess.run([sys.executable, "-m", "rosco.cli", "run", str(folder / f"{case.name}.yaml")],
                          check=False, capture_output=True, text=True, timeout=120, cwd=REPO,
                          env={**os.environ, "ROSCO_BEHAVIOR_PATH": str(folder)})
    assert (done.returncode, done.stdout, done.stderr) == (2, "", f"rosco run: error: {message(case, folder)}\n")


def joint_params(params: tuple[Param, ...]) -> list[Param]:
    """Every parameter (list items' fields included) whose range is a joint's, one per joint."""
    out = []
    for param in params:
        if param.joint:
            out.append(param)
        out += [Param(j, "float", j, unit=param.unit, joint=j) for j in param.joints]
        out += joint_params(param.item) if isinstance(param.item, tuple) else []
    return out


def test_joint_ranges_are_pr2_urdfs_limits_rounded_inward():
    """Not retyped: every angle or height a block takes is checked against its joint's limits in
    the unit people write, never wider (the arm service refuses what is outside)."""
    found = {}
    for block in product_blocks().values():
        for param in joint_params(block.params):
            limits, factor = joint_limits()[param.joint], UNITS[param.unit][1]
            found[param.joint] = param
            if limits.continuous:
                assert param.minimum is None and param.maximum is None
                continue
            assert limits.lower <= param.minimum * factor < limits.lower + 0.01 * factor, param
            assert limits.upper - 0.01 * factor < param.maximum * factor <= limits.upper, param
    assert set(found) == {*ARM_JOINTS["left"], *ARM_JOINTS["right"], *HEAD_JOINTS, TORSO_JOINT}
    assert (found[TORSO_JOINT].minimum, found[TORSO_JOINT].maximum, found[TORSO_JOINT].unit) == (0.0, 33.0, "cm")


# --- the JSON Schema ---------------------------------------------------------------------------

def test_rosco_blocks_schema_prints_the_models_schema():
    done = subprocess.run([sys.executable, "-m", "rosco.cli", "blocks", "--schema"], check=False, capture_output=True,
                          text=True, timeout=120, cwd=REPO)
    assert done.returncode == 0, done.stderr
    printed = json.loads(done.stdout)
    assert printed == behavior_schema() == models().model_json_schema(mode="validation")
    arm = printed["$defs"]["JointSequenceKeyFramesItem"]["properties"]["right"]
    assert (arm["minItems"], arm["maxItems"]) == (7, 7)
    assert arm["prefixItems"][3] == {"minimum": -133.0, "maximum": 0.0, "type": "number",
                                     "description": "r_elbow_flex_joint (deg)"}
    assert printed["$defs"]["SpineParams"]["properties"]["height"]["maximum"] == 33.0


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: str(p.relative_to(REPO)))
def test_the_schema_models_accept_every_shipped_behavior_whole(path: Path):
    """Validated in one go, nested machines through the union of the blocks' states."""
    assert models().model_validate(load(path)).name == path.stem


def test_the_schema_models_refuse_what_the_validator_refuses(folder: Path):
    for name in ("elbow_beyond_its_limit", "six_angle_key_frame", "torso_beyond_its_travel", "nan"):
        with pytest.raises(ValueError):
            models().model_validate(load(folder / f"{name}.yaml"))
