"""The states library and stubs: saved nodes, running one, new behaviors, atomic writes."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from executive import library
from executive.behavior import BehaviorError, load_behavior
from rosco.files import write_file_atomically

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
    write_file_atomically(run_file, library.as_behavior("situate_here").encode())
    assert "situate_here/refine" in dict(load_behavior(run_file).walk())
    nested = rosco("library", "add", "refine", "--from", "behaviors/light_switch.yaml", "--node", "situate/refine")
    assert nested.returncode == 2 and "add it from that file, --node refine" in nested.stderr


def test_a_failed_write_leaves_the_old_file_whole(tmp_path, monkeypatch):
    path = tmp_path / "entry.yaml"
    write_file_atomically(path, b"old: true\n")

    def crash(_fd: int) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(os, "fsync", crash)
    with pytest.raises(OSError):
        write_file_atomically(path, b"new: true\n" * 1000)
    assert path.read_text() == "old: true\n"
    assert [p.name for p in tmp_path.iterdir()] == ["entry.yaml"]


def test_graph_writes_mermaid_and_pictures_with_the_active_node(tmp_path):
    mmd = tmp_path / "handoff.mmd"
    done = rosco("graph", "behaviors/handoff.yaml", "-o", str(mmd), "--active", "wait_for_take/hold_out")
    assert done.returncode == 0, done.stderr
    text = mmd.read_text()
    assert text.startswith("flowchart TD") and "subgraph m_wait_for_take " in text
    assert 's_wait_for_take__hold_out["hold_out<br/><i>sleep</i>"]:::active' in text
    png = tmp_path / "handoff.png"
    assert rosco("graph", "behaviors/handoff.yaml", "-o", str(png)).returncode == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = rosco("graph", "behaviors/handoff.yaml", "-o", str(tmp_path / "x.gif"))
    assert bad.returncode == 2 and "write .svg, .png or .mmd" in bad.stderr


# --- library nodes: a behavior runs a saved entry by name ---------------------------------------

def embedding(folder: Path, *states: str) -> Path:
    """A behavior in `folder` whose states (one YAML line each, under `states:`) start on line 5."""
    path = folder / "uses_entries.yaml"
    path.write_text("format: 1\nname: uses_entries\nstart: situate\nstates:\n" + "".join(f"  {s}\n" for s in states))
    return path


SAVED = ("situate: {library: situate, transitions: {succeeded: swipe, aborted: aborted}}",
         "swipe: {library: swipe, transitions: {succeeded: watch, aborted: aborted}}",
         "watch: {library: watch, transitions: {succeeded: succeeded, aborted: aborted, detected_event: aborted}}")


@pytest.fixture
def saved() -> None:
    """A saved machine (situate: a state_machine), block (swipe) and container (watch: gripper_event)."""
    library.add_from_behavior("situate", REPO / "behaviors" / "light_switch.yaml", "situate")
    library.add_from_behavior("swipe", REPO / "behaviors" / "light_switch.yaml", "swipe")
    library.add_from_behavior("watch", REPO / "behaviors" / "handoff.yaml", "wait_for_take")


def test_a_behavior_runs_saved_entries_by_name(tmp_path, saved):
    behavior = load_behavior(embedding(tmp_path, *SAVED))
    states = behavior.machine.states
    light_switch = load_behavior(REPO / "behaviors" / "light_switch.yaml").machine.states
    handoff = load_behavior(REPO / "behaviors" / "handoff.yaml").machine.states
    # Each node is what its entry holds: the included stub, the block and its parameters, the container's child.
    assert (states["situate"].block.name, states["situate"].library) == ("state_machine", "situate")
    assert list(states["situate"].child.states) == list(light_switch["situate"].child.states)
    assert (states["swipe"].block.name, states["swipe"].params) == ("velocity_priority", light_switch["swipe"].params)
    assert list(states["watch"].child.states) == list(handoff["wait_for_take"].child.states) == ["offer", "hold_out"]
    assert states["watch"].transitions == {"succeeded": "succeeded", "aborted": "aborted", "detected_event": "aborted"}
    assert "watch/hold_out" in dict(behavior.walk())
    assert subprocess.run([sys.executable, "-m", "rosco.cli", "validate", str(tmp_path / "uses_entries.yaml")],
                          capture_output=True, text=True, timeout=60, cwd=REPO).returncode == 0


@pytest.mark.parametrize("change, expected", [
    (("library: swipe", "library: swiep"),
     "{file}:6: state 'swipe': field 'library': no library entry 'swiep'; did you mean 'swipe'? (`rosco library list` "
     "shows the entries)"),
    (("watch, transitions: {", "watch, transitions: {timed_out: aborted, "),
     "{file}:7: state 'watch': field 'transitions.timed_out': library entry 'watch' has no outcome 'timed_out'; "
     "its outcomes: succeeded, aborted, preempted, detected_event"),
    ((", detected_event: aborted", ""),
     "{file}:7: state 'watch': field 'transitions.detected_event': outcome 'detected_event' is not connected: say "
     "where it goes (a state, or one of succeeded, aborted, preempted)"),
    (("{library: swipe,", "{library: swipe, block: sleep,"),
     "{file}:6: state 'swipe': field 'block': a library node runs its entry as saved: give 'library' and "
     "'transitions' only; to change it, copy the entry (`rosco library show NAME`) into this file as a block node"),
])
def test_a_library_node_is_checked_like_any_node(tmp_path, saved, change, expected):
    path = embedding(tmp_path, *(state.replace(*change) for state in SAVED))
    done = subprocess.run([sys.executable, "-m", "rosco.cli", "validate", str(path)], capture_output=True, text=True,
                          timeout=60, cwd=REPO)
    assert (done.returncode, done.stderr) == (2, expected.format(file=path) + "\n")


def test_a_broken_entry_is_named_at_its_own_line(tmp_path, saved):
    entry = library.library_dir() / "swipe.yaml"
    entry.write_text(entry.read_text().replace("time: 3.0", "time: -3.0"))
    (library.library_dir() / "loop.yaml").write_text(
        "format: 1\nname: loop\nblock: gripper_event\nmachine:\n  start: again\n  states:\n"
        "    again: {library: loop, transitions: {succeeded: succeeded, aborted: aborted}}\n")
    (library.library_dir() / "out.yaml").symlink_to("/etc/hostname")
    path = embedding(tmp_path, *SAVED[:2], "watch: {library: loop, transitions: {succeeded: out, aborted: aborted, "
                                           "detected_event: aborted}}",
                     "out: {library: out, transitions: {succeeded: succeeded, aborted: aborted}}")
    with pytest.raises(BehaviorError) as err:
        load_behavior(path)
    line = next(n for n, text in enumerate(entry.read_text().splitlines(), 1) if "time: -3.0" in text)
    assert err.value.problems == [
        f"{entry}:{line}: state 'swipe': field 'params.waypoints[1].time': waypoint 1: must be between 0.05 and 60 s, "
        "got -3",
        f"{library.library_dir() / 'loop.yaml'}:7: state 'watch/again': field 'library': library entry 'loop' "
        "includes itself (through uses_entries.yaml -> loop.yaml)",
        f"{path}:8: state 'out': field 'library': library entry 'out': {library.library_dir() / 'out.yaml'} (a "
        f"symbolic link to /etc/hostname) is outside the folders library entries may be in: {library.library_dir()}; "
        "replace the link with the file itself (nothing was read or written)"]


def test_saving_a_library_node_saves_a_copy_of_its_entry(tmp_path, saved):
    path = embedding(tmp_path, *SAVED)
    library.add_from_behavior("situate_copy", path, "situate")
    assert {k: v for k, v in library.get("situate_copy").items() if k not in ("name", "from")} == \
        {k: v for k, v in library.get("situate").items() if k not in ("name", "from")}
    inside = rosco("library", "add", "offer", "--from", str(path), "--node", "watch/offer")
    assert inside.returncode == 2 and "node 'watch/offer' is in library entry 'watch'" in inside.stderr


def test_an_entry_is_replaced_only_with_force(saved):
    before = (library.library_dir() / "swipe.yaml").read_text()
    again = rosco("library", "add", "swipe", "--from", "behaviors/wave_hello.yaml", "--node", "wave")
    assert again.returncode == 2 and again.stderr.strip().endswith(
        "library entry 'swipe' exists already (" + str(library.library_dir() / "swipe.yaml") + "): add --force to "
        "replace it, or choose another name (nothing was written)")
    assert (library.library_dir() / "swipe.yaml").read_text() == before
    forced = rosco("library", "add", "swipe", "--from", "behaviors/wave_hello.yaml", "--node", "wave", "--force")
    assert forced.returncode == 0 and library.get("swipe")["block"] == "joint_sequence"


def test_library_show_writes_short_lists_on_one_line_and_the_outcomes_to_wire(saved):
    library.add_from_behavior("wave", REPO / "behaviors" / "wave_hello.yaml", "wave")
    shown = rosco("library", "show", "wave")
    assert shown.returncode == 0, shown.stderr
    assert "    - {right: [-30, -20, -90, -90, 0, -20, 0], time: 2.0}\n" in shown.stdout
    assert shown.stdout.startswith("format: 1\nname: wave\nblock: joint_sequence\nparams:\n  key_frames:\n")
    assert shown.stdout.endswith("# in a behavior: a node `library: wave` with transitions for succeeded, aborted "
                                 "(preempted goes up by itself)\n")
    watch = rosco("library", "show", "watch").stdout
    assert "params: {side: right, events: [slip]}\n" in watch and "succeeded, aborted, detected_event" in watch


def test_a_new_behavior_keeps_the_stubs_comments_and_where_your_steps_go(tmp_path):
    target = tmp_path / "my_switch.yaml"
    library.new_from_stub(target, "situate")
    stub = (REPO / "behaviors" / "stubs" / "situate.yaml").read_text().splitlines()
    made = target.read_text().splitlines()
    assert [(a, b) for a, b in zip(stub, made, strict=True) if a != b] == [
        ("name: situate", "name: my_switch"),
        (next(line for line in stub if line.startswith("description:")), "description: started from the situate stub")]
    assert made[0].startswith("# The stub of every manipulation behavior")
    assert any(line.strip().startswith("# --- your steps go here:") for line in made)


def test_a_new_behavior_keeps_its_stubs_includes_pointing_into_the_stubs(tmp_path, monkeypatch):
    stubs = tmp_path / "stubs"
    (stubs / "parts").mkdir(parents=True)
    (stubs / "parts" / "nap.yaml").write_text((REPO / "tests" / "data" / "behaviors" / "nap.yaml").read_text())
    (stubs / "napping.yaml").write_text(
        "# naps\nformat: 1\nname: napping   # renamed by rosco new\nstart: nap\nstates:\n"
        "  nap: {block: state_machine, params: {file: parts/nap.yaml}, transitions: {succeeded: succeeded, "
        "aborted: aborted}}  # keep me\n")
    monkeypatch.setattr(library, "STUBS_DIR", stubs)
    monkeypatch.setenv("ROSCO_BEHAVIOR_PATH", str(stubs))   # where the real stubs folder is: a root
    (tmp_path / "mine").mkdir()
    target = library.new_from_stub(tmp_path / "mine" / "a b.yaml", "napping")
    assert target.read_text() == (
        "# naps\nformat: 1\nname: a b   # renamed by rosco new\nstart: nap\nstates:\n"
        "  nap: {block: state_machine, params: {file: ../stubs/parts/nap.yaml}, transitions: {succeeded: succeeded, "
        "aborted: aborted}}  # keep me\n")
    assert load_behavior(target).machine.states["nap"].child.states["nap"].block.name == "sleep"
