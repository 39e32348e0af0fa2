"""Behaviors cannot make the executive read or write files outside their folders (executive.confine).

Every refused file here holds a key given twice, which the YAML loader's message would quote
("SECRET_TOKEN"): a refusal that does not quote it did not read the file, and one control per
test shows the same file is quoted when it is allowed.
"""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import threading
import uuid
from pathlib import Path

import pytest

from executive import library
from executive.behavior import load_behavior
from executive.blocks.speak import speech_command
from executive.confine import BEHAVIORS_DIR, library_dir, speech_dir
from executive.engine import run_node
from executive.services import Services
from lcmtypes import executive_command_t, executive_status_t
from rosco.bus import Bus
from rosco.clock import Clock
from rosco.errors import UserError
from tests.support import REPO, wait_for

SECRET = "SECRET_TOKEN: 1\nSECRET_TOKEN: 2\n"
TOKEN = "SECRET_TOKEN"


def rosco(*args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "rosco.cli", *args], check=False, capture_output=True,
                          text=True, timeout=timeout, cwd=REPO)


def one_state(name: str, block: str, params: str, outcomes: str = "succeeded: succeeded, aborted: aborted") -> str:
    return (f"format: 1\nname: {name}\nstart: {name}\nstates:\n"
            f"  {name}: {{block: {block}, params: {params}, transitions: {{{outcomes}}}}}\n")


def listing(folder: Path) -> dict[str, str]:
    """Every file and link under `folder` with its content or target: what 'nothing written' is checked on."""
    return {str(p): os.readlink(p) if p.is_symlink() else p.read_text(errors="replace")
            for p in sorted(folder.rglob("*")) if p.is_symlink() or p.is_file()}


@pytest.fixture
def layout(tmp_path: Path) -> Path:
    """mine/ (a person's folder), out/secret.yaml (a file behaviors must not reach)."""
    (tmp_path / "mine").mkdir()
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "secret.yaml").write_text(SECRET)
    return tmp_path


def test_nested_files_and_links_outside_the_folders_are_refused_unread(layout: Path):
    mine = layout / "mine"
    up = "../" * len(mine.parts[1:])                       # enough to climb from mine/ to /
    files = {
        "absolute": one_state("grab", "state_machine", "{file: /etc/passwd}"),
        "climbing": one_state("grab", "state_machine", f"{{file: {up}etc/hostname}}"),
        "linked": one_state("grab", "state_machine", "{file: link.yaml}"),
        "nested": one_state("situate", "state_machine", "{file: middle.yaml}"),
        "middle": one_state("refine", "state_machine", "{file: ../out/secret.yaml}"),
    }
    for name, text in files.items():
        (mine / f"{name}.yaml").write_text(text)
    (mine / "link.yaml").symlink_to(layout / "out" / "secret.yaml")
    before = listing(layout)
    done = rosco("validate", *(str(mine / f"{n}.yaml") for n in ("absolute", "climbing", "linked", "nested")))
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
    lines = done.stderr.splitlines()
    expected = {
        f"{mine}/absolute.yaml:5: state 'grab': field 'params.file': /etc/passwd is outside the folders",
        f"{mine}/climbing.yaml:5: state 'grab': field 'params.file': '{up}etc/hostname' is /etc/hostname, outside",
        (f"{mine}/linked.yaml:5: state 'grab': field 'params.file': 'link.yaml' is {mine}/link.yaml (a symbolic "
         f"link to {layout}/out/secret.yaml), outside"),
        (f"{mine}/middle.yaml:5: state 'situate/refine': field 'params.file': '../out/secret.yaml' is "
         f"{layout}/out/secret.yaml, outside"),
    }
    for start in expected:
        line = next((ln for ln in lines if ln.startswith(start)), None)
        assert line is not None, f"no line starting {start!r} in:\n{done.stderr}"
        # Where references may point, and how to allow one more folder:
        assert f"may reference: {BEHAVIORS_DIR}, {library_dir()}, {mine};" in line, line
        assert "or allow its folder: ROSCO_BEHAVIOR_PATH=" in line, line
    assert len(lines) == 4 and TOKEN not in done.stderr
    assert listing(layout) == before
    # Control: beside the top-level file, the same file is read (and its content quoted).
    (layout / "out" / "reads.yaml").write_text(one_state("grab", "state_machine", "{file: secret.yaml}"))
    control = rosco("validate", str(layout / "out" / "reads.yaml"))
    assert control.returncode == 2 and TOKEN in control.stderr


def test_rosco_run_refuses_a_file_outside_the_folders_before_sending_anything(layout: Path, monkeypatch):
    mine = layout / "mine"
    behavior = mine / "nap.yaml"
    behavior.write_text(one_state("nap", "sleep", "{seconds: 0.1}"))
    (layout / "allowed").mkdir()
    (layout / "allowed" / "link.yaml").symlink_to(behavior)
    monkeypatch.setenv("ROSCO_BEHAVIOR_PATH", str(layout / "allowed"))
    sent: list[executive_command_t] = []
    with Bus("confine-run-test") as bus:
        bus.subscribe("executive/command", executive_command_t, sent.append)
        for path, named in ((behavior, f"{behavior} is"), (layout / "allowed" / "link.yaml",
                                                          f"{layout}/allowed/link.yaml (a symbolic link to {behavior}) is")):
            done = rosco("run", str(path), timeout=30)
            assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
            assert f"{named} outside the folders the executive runs behavior files from: {BEHAVIORS_DIR}, " \
                   f"{library_dir()}, {layout / 'allowed'};" in done.stderr, done.stderr
            assert f"ROSCO_BEHAVIOR_PATH={layout / 'allowed'}{os.pathsep}{mine} in the environment of the " \
                   "executive" in done.stderr, done.stderr
        monkeypatch.setenv("ROSCO_BEHAVIOR_PATH", "relative/folder")
        relative = rosco("run", str(behavior), timeout=30)
        assert relative.returncode == 2 and "Traceback" not in relative.stderr
        assert "ROSCO_BEHAVIOR_PATH: 'relative/folder' is not an absolute folder" in relative.stderr
    assert sent == []


def run_and_wait(bus: Bus, statuses: list[executive_status_t], file: str) -> executive_status_t:
    cmd = executive_command_t()
    cmd.command, cmd.file, cmd.run_id = "run", file, uuid.uuid4().hex[:8]
    bus.publish("executive/command", cmd)
    assert wait_for(lambda: any(s.run_id == cmd.run_id and s.state == "idle" and s.last_outcome for s in statuses), 15)
    return next(s for s in statuses if s.run_id == cmd.run_id and s.state == "idle" and s.last_outcome)


def test_the_executive_refuses_a_command_naming_a_file_outside_its_folders_unread(processes, layout: Path):
    allowed = layout / "allowed"
    allowed.mkdir()
    (allowed / "secret.yaml").write_text(SECRET)
    (allowed / "link.yaml").symlink_to(layout / "out" / "secret.yaml")
    processes.python("-m", "executive", env={"ROSCO_BEHAVIOR_PATH": str(allowed)})
    statuses: list[executive_status_t] = []
    with Bus("confine-executive-test") as bus:
        bus.subscribe("executive/status", executive_status_t, statuses.append)
        assert wait_for(lambda: statuses, 20), "the executive never published its status"
        for file, named in (("/etc/passwd", "/etc/passwd is"),
                            (str(layout / "out" / "secret.yaml"), f"{layout}/out/secret.yaml is"),
                            (str(allowed / "link.yaml"),
                             f"{allowed}/link.yaml (a symbolic link to {layout}/out/secret.yaml) is")):
            status = run_and_wait(bus, statuses, file)
            assert status.last_outcome == "invalid" and status.behavior == file, status.reason
            assert status.reason.startswith(f"executive command 'run': field 'file': {named} outside the folders "
                                            f"the executive runs behavior files from: {BEHAVIORS_DIR}, "
                                            f"{library_dir()}, {allowed};"), status.reason
            assert "ROSCO_BEHAVIOR_PATH=" in status.reason and TOKEN not in status.reason
        relative = run_and_wait(bus, statuses, "secret.yaml")
        assert relative.last_outcome == "invalid" and "is a relative path" in relative.reason
        assert TOKEN not in relative.reason
        # Control: inside its folders, the same content is read and quoted.
        control = run_and_wait(bus, statuses, str(allowed / "secret.yaml"))
        assert control.last_outcome == "invalid" and TOKEN in control.reason


def test_library_names_and_entries_stay_in_the_library(layout: Path):
    nap = REPO / "tests" / "data" / "behaviors" / "nap.yaml"
    escaping = rosco("library", "add", "../../evil", "--from", str(nap), "--node", "nap")
    assert escaping.returncode == 2 and "'../../evil' is not a usable name" in escaping.stderr
    assert "Traceback" not in escaping.stderr and not library_dir().exists()
    library_dir().mkdir(parents=True)
    (library_dir() / "linked.yaml").symlink_to(layout / "out" / "secret.yaml")
    (library_dir() / "reaching.yaml").write_text(
        "format: 1\nname: reaching\nblock: state_machine\nparams: {file: ../../out/secret.yaml}\n")
    before = listing(layout)
    shown = rosco("library", "show", "linked")
    assert shown.returncode == 2 and "Traceback" not in shown.stderr
    assert shown.stderr.startswith(f"rosco library: error: library entry 'linked': {library_dir()}/linked.yaml "
                                   f"(a symbolic link to {layout}/out/secret.yaml) is outside the folders library "
                                   f"entries may be in: {library_dir()}; replace the link"), shown.stderr
    listed = rosco("library", "list")
    assert listed.returncode == 2 and "library entry 'linked'" in listed.stderr and "reaching" in listed.stdout
    ran = rosco("library", "run", "reaching")
    assert ran.returncode == 2 and "Traceback" not in ran.stderr
    assert re.search(rf"{re.escape(str(library_dir()))}/\.runs/reaching\.yaml:\d+: state 'reaching': field "
                     rf"'params\.file': '{re.escape(str(library_dir()))}/\.\./\.\./out/secret\.yaml' is "
                     rf"{re.escape(str(layout))}/out/secret\.yaml, outside the folders behavior files may reference",
                     ran.stderr), ran.stderr
    for done in (shown, listed, ran):
        assert TOKEN not in done.stdout + done.stderr
    assert listing(layout) == before     # nothing left in library/.runs either
    removed = rosco("library", "remove", "linked")
    assert removed.returncode == 0 and not os.path.lexists(library_dir() / "linked.yaml")
    assert (layout / "out" / "secret.yaml").read_text() == SECRET   # the link went, not its target


def test_stubs_are_plain_names_of_files_in_the_stubs_folder(layout: Path, monkeypatch):
    target = layout / "mine" / "new.yaml"
    for stub in ("../../../etc/passwd", "/etc/passwd"):
        done = rosco("new", str(target), "--from", stub)
        assert done.returncode == 2 and f"no stub '{stub}'; stubs: situate" in done.stderr
    stubs = layout / "stubs"
    stubs.mkdir()
    (stubs / "leaky.yaml").symlink_to(layout / "out" / "secret.yaml")
    monkeypatch.setattr(library, "STUBS_DIR", stubs)
    with pytest.raises(UserError) as err:
        library.new_from_stub(target, "leaky")
    assert f"stub 'leaky': {stubs}/leaky.yaml (a symbolic link to {layout}/out/secret.yaml) is outside the " \
           f"folders stubs may be in: {stubs}" in str(err.value)
    assert TOKEN not in str(err.value) and not target.exists()


@pytest.mark.parametrize("wav, problem", [
    ("../x.wav", "'../x.wav' is a path: give a plain file name such as hello.wav"),
    ("/tmp/x.wav", "'/tmp/x.wav' is a path: give a plain file name such as hello.wav"),
    ("-w", "'-w' starts with '-': give a plain file name such as hello.wav"),
    ("speech", "'speech' is not a usable file name: letters, digits, '_', '-' and '.', ending in .wav"),
])
def test_speak_writes_only_plain_wav_names_in_the_speech_folder(tmp_path: Path, wav: str, problem: str):
    path = tmp_path / "say.yaml"
    path.write_text(one_state("hello", "speak", f'{{text: hi, wav_file: "{wav}"}}'))
    done = rosco("validate", str(path))
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.startswith(f"{path}:5: state 'hello': field 'params.wav_file': {problem}"), done.stderr
    assert f"speech files are written into $ROSCO_HOME/speech/ (here {speech_dir()})" in done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["say.yaml"]


def test_the_voice_must_be_a_voice_name(tmp_path: Path):
    path = tmp_path / "say.yaml"
    path.write_text(one_state("hello", "speak", '{text: hi, voice: "-w/tmp/x"}'))
    done = rosco("validate", str(path))
    assert done.returncode == 2
    assert f"{path}:5: state 'hello': field 'params.voice': '-w/tmp/x' is not a voice name" in done.stderr


def test_the_engine_gets_options_only_and_the_text_on_its_standard_input():
    assert speech_command("espeak-ng", "en-us") == ["espeak-ng", "--stdin", "-v", "en-us"]
    assert speech_command("espeak", "en", ".hi.wav.1234.part") == ["espeak", "--stdin", "-v", "en", "-w",
                                                                      ".hi.wav.1234.part"]
    for voice in ("-w", "../en", "en us"):
        with pytest.raises(ValueError):
            speech_command("espeak-ng", voice)


FAKE_ENGINE = """#!{python}
import json, os, sys
args = sys.argv[1:]
text = sys.stdin.read()
if "-w" in args:
    with open(args[args.index("-w") + 1], "wb") as out:
        out.write(b"RIFF" + text.encode())
with open(os.environ["FAKE_ENGINE_LOG"], "w") as log:
    json.dump({{"argv": args, "stdin": text, "cwd": os.getcwd()}}, log)
sys.exit(int(os.environ.get("FAKE_ENGINE_EXIT", "0")))
"""


@pytest.mark.parametrize("exit_code", [0, 1])
def test_a_text_that_looks_like_options_is_only_ever_spoken(tmp_path: Path, monkeypatch, exit_code: int):
    """espeak-ng is not installed here: an engine of the same name records what it was given."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    (bin_dir / "espeak-ng").write_text(FAKE_ENGINE.format(python=sys.executable))
    (bin_dir / "espeak-ng").chmod(0o755)
    monkeypatch.setenv("PATH", f"{bin_dir}{os.pathsep}{os.environ['PATH']}")
    monkeypatch.setenv("FAKE_ENGINE_LOG", str(tmp_path / "engine.json"))
    monkeypatch.setenv("FAKE_ENGINE_EXIT", str(exit_code))
    evil = tmp_path / "evil.wav"
    text = f"-w {evil} --compile=en --version"
    path = tmp_path / "say.yaml"
    path.write_text(one_state("hello", "speak", f'{{text: "{text}", wav_file: hello.wav}}'))
    state = load_behavior(path).machine.states["hello"]
    with Bus("speak-test") as bus:
        services = Services(bus, Clock(bus, "wall"))
        outcome, reason = run_node(state, "hello", services, threading.Event())
        services.close()
    seen = json.loads((tmp_path / "engine.json").read_text())
    assert seen["argv"][:3] == ["--stdin", "-v", "en"] and text not in " ".join(seen["argv"])
    assert seen["stdin"] == text and seen["cwd"] == str(speech_dir())
    assert not evil.exists()
    if exit_code == 0:
        assert outcome == "succeeded", reason
        assert [p.name for p in speech_dir().iterdir()] == ["hello.wav"]
        assert (speech_dir() / "hello.wav").read_bytes() == b"RIFF" + text.encode()
    else:
        assert outcome == "aborted" and "espeak-ng failed" in reason
        assert list(speech_dir().iterdir()) == []      # no half-written file left
