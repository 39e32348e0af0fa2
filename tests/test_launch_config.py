"""Launch files are checked completely before anything starts, with one actionable line per problem."""
from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from rosco.bus import DEFAULT_LCM_URL
from rosco.errors import UserError
from rosco.launch.cli import main
from rosco.launch.config import find_launch_file, load_launch_set
from rosco.launch.runner import set_lcm_url
from tests.support import REPO


def write(tmp_path: Path, text: str, name: str = "bad.yaml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text).lstrip("\n"))
    return path


# Each case: the file, then the line, process and field its single error must name, and a
# phrase of the advice.
BAD_FILES = {
    "typo": ("""
        name: t
        processes:
          - name: worker
            cmd: [sleep, "1000"]
            respwan: true
        """, 5, "'worker'", "respwan", "did you mean 'respawn'?"),
    "missing name": ("""
        name: t
        processes:
          - cmd: [sleep, "1000"]
        """, 3, "#1", "name", "is missing; give a name for every process"),
    "module and cmd": ("""
        name: t
        processes:
          - name: worker
            module: json.tool
            cmd: [sleep, "1000"]
        """, 5, "'worker'", "cmd", "not both"),
    "neither module nor cmd": ("""
        name: t
        processes:
          - name: worker
            respawn: true
        """, 3, "'worker'", "module", "give 'module'"),
    "wrong type": ("""
        name: t
        processes:
          - name: worker
            cmd: [sleep, "1000"]
            respawn: "yes"
        """, 5, "'worker'", "respawn", "true or false"),
    "negative delay": ("""
        name: t
        processes:
          - name: worker
            cmd: [sleep, "1000"]
            respawn: true
            respawn_delay: -0.5
        """, 6, "'worker'", "respawn_delay", "number >= 0"),
    "bad max_respawns": ("""
        name: t
        processes:
          - name: worker
            cmd: [sleep, "1000"]
            respawn: true
            max_respawns: -2
        """, 6, "'worker'", "max_respawns", "-1 for unlimited"),
    "duplicate names": ("""
        name: t
        processes:
          - name: worker
            cmd: [sleep, "1000"]
          - name: worker
            cmd: [sleep, "2000"]
        """, 5, "'worker'", "name", "already the name of the process at line 3"),
    "module not importable": ("""
        name: t
        processes:
          - name: worker
            module: no_such_module_for_rosco_tests
        """, 4, "'worker'", "module", "cannot be found"),
    "env not a mapping": ("""
        name: t
        processes:
          - name: worker
            cmd: [sleep, "1000"]
            env: [A=1]
        """, 5, "'worker'", "env", "mapping of variable names"),
    "program not found": ("""
        name: t
        processes:
          - name: worker
            cmd: no-such-program-for-rosco-tests --flag
        """, 4, "'worker'", "cmd", "not an executable on PATH"),
    "required and respawn": ("""
        name: t
        processes:
          - name: worker
            cmd: [sleep, "1000"]
            respawn: true
            required: true
        """, 6, "'worker'", "required", "choose one"),
}


@pytest.mark.parametrize("case", list(BAD_FILES))
def test_check_names_file_line_process_and_field(case: str, tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    text, line, process, field, advice = BAD_FILES[case]
    path = write(tmp_path, text)
    assert main(["launch", "--check", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith(f"rosco launch: error: {path}:{line}: process {process}: "
                             f"field '{field}': "), err[0]
    assert advice in err[0]


def test_malformed_yaml_names_its_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write(tmp_path, """
        name: t
        processes:
          - name: worker
            cmd: [sleep, "1000"
          - name: other
        """)
    assert main(["launch", "--check", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{path}:5: not valid YAML" in err[0], err
    assert "starts at line 4" in err[0]


def test_unknown_top_level_field(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write(tmp_path, """
        name: t
        shutdown_timout: 2
        processes:
          - name: worker
            cmd: [sleep, "1000"]
        """)
    assert main(["launch", "--check", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"rosco launch: error: {path}:2: field 'shutdown_timout': unknown field; "
                   f"did you mean 'shutdown_timeout'?"]


def test_every_problem_is_reported_in_file_order(tmp_path: Path) -> None:
    path = write(tmp_path, """
        name: t
        processes:
          - name: a
            cmd: [sleep, "1000"]
            respawn_delay: -1
          - name: b
            module: no_such_module_for_rosco_tests
            max_respawn: 2
        """)
    with pytest.raises(UserError) as err:
        load_launch_set(path)
    lines = [problem.split(":")[1] for problem in err.value.problems]
    assert lines == ["5", "7", "8"]


def test_items_are_counted_from_one(tmp_path: Path) -> None:
    """The first process is process #1 and the first word of a list is [1]: no message counts from 0."""
    path = write(tmp_path, """
        name: t
        processes:
          - cmd: [[sleep], "1000"]
            args: [[x], b]
          - name: worker
            cmd: [sleep, "1000"]
            args: [a, [y]]
        """)
    with pytest.raises(UserError) as err:
        load_launch_set(path)
    assert err.value.problems == [
        f"{path}:3: process #1: field 'name': is missing; give a name for every process (letters, digits, "
        "'_', '-', '.')",
        f"{path}:3: process #1: field 'cmd[1]': every item must be text or a number, got ['sleep']; quote it",
        f"{path}:4: process #1: field 'args[1]': must be text or a number, got ['x']; quote it",
        f"{path}:7: process 'worker': field 'args[2]': must be text or a number, got ['y']; quote it"]


def test_bad_file_starts_nothing(tmp_path: Path) -> None:
    """Without --check too: exit 2, one line, no traceback, no log folder, no child."""
    marker = tmp_path / "started"
    path = write(tmp_path, f"""
        name: t
        processes:
          - name: good
            cmd: [touch, "{marker}"]
          - name: bad
            cmd: [sleep, "1000"]
            respawn_delay: soon
        """)
    home = tmp_path / "rosco_home"
    result = subprocess.run([sys.executable, "-m", "rosco.launch", "launch", str(path)],
                            capture_output=True, text=True, timeout=30, cwd=REPO)
    assert result.returncode == 2
    assert result.stdout == ""
    assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr
    assert f"{path}:7: process 'bad': field 'respawn_delay'" in result.stderr
    assert not (home / "logs").exists()
    assert not marker.exists()


def test_default_set_checks_ok(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["launch", "--check", "default"]) == 0
    default = load_launch_set("default")
    assert capsys.readouterr().out.startswith(f"ok: {len(default.processes)} processes")
    assert default.process("diagnostics").module == "services.diagnostics"
    assert default.process("sim_bridge").required


def test_unknown_set_name_is_a_user_error() -> None:
    with pytest.raises(UserError, match="no launch set named 'nope'; use one of: default"):
        find_launch_file("nope")


def test_defaults_and_parsed_fields(tmp_path: Path) -> None:
    path = write(tmp_path, """
        name: t
        lcm_url: udpm://239.255.76.67:7700?ttl=0
        processes:
          - name: worker
            cmd: sleep 1000
            args: [--rate, 10]
            env: {RATE: 10}
            cwd: .
        """)
    launch_set = load_launch_set(path)
    worker = launch_set.process("worker")
    assert launch_set.shutdown_timeout == 5.0 and launch_set.lcm_url.endswith(":7700?ttl=0")
    assert worker.argv() == ["sleep", "1000", "--rate", "10"]
    assert worker.env == {"RATE": "10"} and worker.cwd == tmp_path.resolve()
    assert (worker.respawn, worker.respawn_delay, worker.max_respawns, worker.required) == \
        (False, 1.0, 3, False)


def test_lcm_url_precedence(monkeypatch: pytest.MonkeyPatch) -> None:
    file_url = "udpm://239.255.76.67:7700?ttl=0"
    monkeypatch.setenv("LCM_DEFAULT_URL", "udpm://239.255.76.67:7701?ttl=0")
    assert set_lcm_url(None, file_url) == "udpm://239.255.76.67:7701?ttl=0"
    assert set_lcm_url("memq://", file_url) == "memq://"
    monkeypatch.delenv("LCM_DEFAULT_URL")
    assert set_lcm_url(None, file_url) == file_url
    assert set_lcm_url(None, None) == DEFAULT_LCM_URL
