"""The states library and stubs: saved nodes, running one, new behaviors, atomic writes."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from executive import library
from executive.behavior import load_behavior

REPO = Path(__file__).resolve().parents[1]


def rosco(*args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "rosco.cli", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=REPO)


def test_a_saved_node_is_listed_shown_run_and_removed(processes):
    saved = rosco("library", "add", "short_nap", "--from", "tests/data/behaviors/nap.yaml", "--node", "nap")
    assert saved.returncode == 0, saved.stderr
    assert "short_nap" in rosco("library", "list").stdout
    assert "block: sleep" in rosco("library", "show", "short_nap").stdout
    processes.python("-m", "executive")
    ran = rosco("library", "run", "short_nap")
    assert ran.returncode == 0 and "short_nap: succeeded" in ran.stdout, ran.stdout + ran.stderr
    assert rosco("library", "remove", "short_nap").returncode == 0
    missing = rosco("library", "show", "short_nap")
    assert missing.returncode == 2 and "no library entry 'short_nap'" in missing.stderr


def test_new_behaviors_start_from_a_stub_and_are_never_overwritten(tmp_path):
    target = tmp_path / "my_switch.yaml"
    made = rosco("new", str(target), "--from", "situate")
    assert made.returncode == 0 and f"wrote {target}" in made.stdout
    # Outside the executive's folders: it says how to run it.
    assert f"note: to run it, {target} is outside the folders the executive runs behavior files from" in made.stderr
    assert f"ROSCO_BEHAVIOR_PATH={tmp_path}" in made.stderr
    behavior = load_behavior(target)
    assert behavior.name == "my_switch" and behavior.machine.start == "tuck_arms"
    assert [p.name for p in tmp_path.iterdir() if p.name != "rosco_home"] == ["my_switch.yaml"]   # no temp left
    before = target.read_text()
    again = rosco("new", str(target))
    assert again.returncode == 2 and "exists already" in again.stderr and target.read_text() == before
    dangling = tmp_path / "dangling.yaml"
    dangling.symlink_to(tmp_path / "nowhere" / "x.yaml")
    linked = rosco("new", str(dangling))
    assert linked.returncode == 2 and "exists already" in linked.stderr and not (tmp_path / "nowhere").exists()
    unknown = rosco("new", str(tmp_path / "x.yaml"), "--from", "nope")
    assert unknown.returncode == 2 and "no stub 'nope'" in unknown.stderr


def test_a_saved_node_keeps_pointing_at_the_files_it_includes():
    """light_switch's situate includes stubs/situate.yaml, relative to behaviors/: saved absolute."""
    path = library.add_from_behavior("situate_here", REPO / "behaviors" / "light_switch.yaml", "situate")
    entry = library.get("situate_here")
    assert entry["params"]["file"] == str(REPO / "behaviors" / "stubs" / "situate.yaml")
    assert path == library.library_dir() / "situate_here.yaml"
    run_file = library.library_dir() / ".runs" / "situate_here.yaml"
    library.write_atomically(run_file, library.as_behavior("situate_here"))
    assert "situate_here/refine" in dict(load_behavior(run_file).walk())
    nested = rosco("library", "add", "refine", "--from", "behaviors/light_switch.yaml", "--node", "situate/refine")
    assert nested.returncode == 2 and "add it from that file, --node refine" in nested.stderr


def test_a_failed_write_leaves_the_old_file_whole(tmp_path, monkeypatch):
    path = tmp_path / "entry.yaml"
    library.write_atomically(path, "old: true\n")

    def crash(_fd: int) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(os, "fsync", crash)
    with pytest.raises(OSError):
        library.write_atomically(path, "new: true\n" * 1000)
    assert path.read_text() == "old: true\n"
    assert [p.name for p in tmp_path.iterdir()] == ["entry.yaml"]


def test_graph_writes_mermaid_and_pictures_with_the_active_node(tmp_path):
    mmd = tmp_path / "handoff.mmd"
    done = rosco("graph", "behaviors/handoff.yaml", "-o", str(mmd), "--active", "wait_for_take/hold_out")
    assert done.returncode == 0, done.stderr
    text = mmd.read_text()
    assert text.startswith("flowchart TD") and "-->|start|" in text
    assert "style" in text and "wait_for_take/hold_out" in text
    png = tmp_path / "handoff.png"
    assert rosco("graph", "behaviors/handoff.yaml", "-o", str(png)).returncode == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = rosco("graph", "behaviors/handoff.yaml", "-o", str(tmp_path / "x.gif"))
    assert bad.returncode == 2 and "write .svg, .png or .mmd" in bad.stderr
