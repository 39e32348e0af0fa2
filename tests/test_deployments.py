"""Deployments: the task frame is tag pose ∘ offset; the store survives restarts and kills in the
middle of a write; the shipped ones land on their mechanisms; mistakes get one-line errors."""
from __future__ import annotations

import json
import math
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pybullet as p
import pytest
from scipy.spatial.transform import Rotation

from homes.deployments import Deployment, DeploymentError, DeploymentStore, Offset, load_deployments_file, task_frame
from rosco.cli import main as rosco
from rosco.frames import Transform
from sim_bridge.world import Home
from tests.support import REPO, wait_for

WRITER = """
from homes.deployments import DeploymentStore
store = DeploymentStore("default")
while True:
    store.adjust("living_light", (0.001, 0.0, 0.0), (0.0, 0.0, 0.0))
"""


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "rosco.cli", *args], capture_output=True, text=True,
                          timeout=60, cwd=REPO)


def test_the_task_frame_is_the_tag_pose_composed_with_the_offset_and_a_2cm_nudge_moves_it_2cm():
    store = DeploymentStore("default")
    tag = Transform(np.array([4.9, 1.0, 1.25]), Rotation.from_euler("xyz", [90, 0, -90], degrees=True))
    drawer = store.add(Deployment("drawer", "behaviors/open_drawer.yaml", 0, Offset((0.1, -0.3, 0.05), (0, 0, 90))))
    frame = task_frame(tag, drawer)
    offset = Transform(np.array([0.1, -0.3, 0.05]), Rotation.from_euler("z", 90, degrees=True))
    assert np.allclose(frame.matrix(), tag.matrix() @ offset.matrix())
    _, nudged = store.adjust("drawer", (0.02, 0.0, 0.0), (0.0, 0.0, 0.0))
    moved = task_frame(tag, nudged).translation - frame.translation
    assert np.linalg.norm(moved) == pytest.approx(0.02, abs=1e-9)
    assert np.allclose(moved, frame.rotation.apply([0.02, 0.0, 0.0]))      # along the task frame's own x
    _, turned = store.adjust("drawer", (0.0, 0.0, 0.0), (0.0, 0.0, 10.0))
    assert math.degrees((task_frame(tag, nudged).rotation.inv() * task_frame(tag, turned).rotation).magnitude()) \
        == pytest.approx(10.0)
    assert np.allclose(task_frame(tag, turned).translation, task_frame(tag, nudged).translation)


def test_the_signature_changes_with_every_write_and_only_then():
    """Readers (perception's task frames) skip reading a store whose signature did not change."""
    store = DeploymentStore("default")
    store.list()
    before = store.signature()
    store.list()
    assert store.signature() == before
    store.adjust("living_light", (0.001, 0.0, 0.0), (0.0, 0.0, 0.0))
    after = store.signature()
    assert after != before
    store.get("living_light")
    assert store.signature() == after
    DeploymentStore("default").remove("living_light")      # another writer: the same file changes
    assert store.signature() != after


def test_shipped_deployments_cover_every_tagged_mechanism_and_land_on_it():
    client = p.connect(p.DIRECT)
    try:
        home = Home(client, "default")
        shipped = {d.name: d for d in DeploymentStore("default").list()}
        tags = {m.state()["id"]: m for m in home.mechanisms.values() if m.kind == "aruco_tag"}
        for name, tag in ((n[:n.index("_aruco_tag")] if "_aruco_tag" in n else n.removesuffix("_tag"), m)
                          for n, m in home.mechanisms.items() if m.kind == "aruco_tag"):
            deployment = shipped[name]
            assert deployment.tag_id == tag.marker_id, name
            truth = tag.state()
            frame = task_frame(Transform.from_xyz_quat(truth["xyz"], truth["quat"]), deployment)
            assert frame.rotation.apply([0, 0, 1])[2] > 0.9999, f"{name}: task frame z is not up"
            mechanism = home.mechanisms[name]
            if mechanism.kind in ("light_switch", "rocker_switch"):     # origin: the plate on the wall
                assert np.linalg.norm(frame.translation - np.array(mechanism.pose.xyz)) < 1e-3, name
                out = Rotation.from_quat(mechanism.pose.quat).apply([1, 0, 0])
                assert frame.rotation.apply([1, 0, 0]) @ out > 0.9999, f"{name}: x is not out of the wall"
        assert set(tags) == {d.tag_id for d in shipped.values()}
    finally:
        p.disconnect(client)


def test_deployments_survive_a_restart(capsys):
    added = cli("deploy", "add", "kitchen_drawer", "--behavior", "behaviors/not_written_yet.yaml", "--tag", "2",
                "--offset", "0.1", "-0.2", "0.3", "0", "90", "0", "--allow-missing", "--note", "spoons")
    assert added.returncode == 0, added.stderr
    assert "does not exist yet" in added.stderr                        # a clear warning, and stored
    shown = cli("deploy", "show", "kitchen_drawer", "--json")           # a new process reads it back
    assert shown.returncode == 0, shown.stderr
    record = json.loads(shown.stdout)
    assert record["tag"] == 2 and record["offset"] == {"xyz": [0.1, -0.2, 0.3], "rpy_deg": [0.0, 90.0, 0.0]}
    assert record["note"] == "spoons" and record["frame"] == "task_kitchen_drawer" and not record["behavior_found"]
    DeploymentStore("default").adjust("kitchen_drawer", (0.0, 0.0, -0.05), (0.0, 0.0, 0.0))   # its own axes
    assert rosco(["deploy", "list", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    drawer = next(d for d in listed if d["name"] == "kitchen_drawer")
    down = Rotation.from_euler("xyz", [0, 90, 0], degrees=True).apply([0.0, 0.0, -0.05])   # its own -z
    assert drawer["offset"]["xyz"] == pytest.approx(np.add([0.1, -0.2, 0.3], down)) and drawer["revision"] == 2
    assert len(listed) == 16                                             # the 15 shipped ones too
    assert rosco(["deploy", "remove", "kitchen_drawer"]) == 0
    assert "kitchen_drawer" not in [d.name for d in DeploymentStore("default").list()]
    assert DeploymentStore("other_home").list() == []                    # homes are apart


def check_consistent(path: Path) -> dict[str, int]:
    """The database is sound and every row matches its history: each write was all or nothing."""
    db = sqlite3.connect(path)
    try:
        assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        revisions = {}
        for name, revision, x, yaw in db.execute("SELECT name, revision, x, yaw FROM deployments"):
            count, last = db.execute("SELECT COUNT(*), MAX(revision) FROM history WHERE name = ?", (name,)).fetchone()
            assert count == revision == last, (name, count, revision, last)
            hx, hyaw = db.execute("SELECT x, yaw FROM history WHERE name = ? AND revision = ?", (name, revision)).fetchone()
            assert (hx, hyaw) == (x, yaw), name
            revisions[name] = revision
        return revisions
    finally:
        db.close()


def test_a_kill_in_the_middle_of_writes_leaves_the_old_or_the_new_row(processes):
    store = DeploymentStore("default")
    start = store.get("living_light")
    for round_, extra_s in enumerate((0.0, 0.13, 0.29)):
        writer = processes.python("-c", WRITER)
        floor = store.get("living_light").revision + 20
        assert wait_for(lambda: store.get("living_light").revision >= floor, 30), "the writer does not write"
        time.sleep(extra_s)                       # somewhere in the middle of some write
        writer.send_signal(signal.SIGKILL)
        writer.wait(10)
        revision = check_consistent(store.path)["living_light"]
        after = store.get("living_light")            # a new reader sees the last committed write
        assert after.revision == revision >= floor, round_
        step = start.offset.transform().rotation.apply([0.001, 0.0, 0.0])    # 1 mm along the task frame's x
        assert np.allclose(after.offset.xyz, np.array(start.offset.xyz) + (revision - 1) * step, atol=1e-6)
        assert np.allclose(after.offset.rpy_deg, start.offset.rpy_deg, atol=1e-6)
    store.adjust("living_light", (0.0, 0.01, 0.0), (0.0, 0.0, 0.0))      # and it still takes writes
    check_consistent(store.path)


def test_an_import_is_all_or_none(tmp_path: Path):
    store = DeploymentStore("default")
    bad = tmp_path / "mine.yaml"
    bad.write_text("format: 1\ndeployments:\n"
                   "  - {name: a, behavior: behaviors/a.yaml, tag: 1, offset: {xyz: [0, 0, 0.1]}}\n"
                   "  - {name: b, behavior: behaviors/b.yaml, tag: 2}\n"
                   "  - {name: c, behavior: behaviors/c.yaml, tag: 3, offset: {xyz: [0, 0, 0.1], rpy_deg: [0, x]}}\n"
                   "  - {name: d, behavior: behaviors/d.yaml, tag: 4, note: fine, offest: {xyz: [0, 0, 0]}}\n")
    with pytest.raises(DeploymentError) as refused:
        store.import_file(bad)
    # Every problem of the file at once, each with its line and field; unknown keys too.
    assert str(refused.value).splitlines() == [
        f"{bad}:5: deployments[3]: field 'offset.rpy_deg[2]': must be a number, got 'x'",
        f"{bad}:6: deployments[4]: field 'offest': unknown field; did you mean 'offset'?"]
    assert not {"a", "b"} & {d.name for d in store.list()}
    good = tmp_path / "good.yaml"
    good.write_text("format: 1\ndeployments:\n  - {name: a, behavior: behaviors/a.yaml, tag: 1}\n"
                    "  - {name: living_light, behavior: behaviors/other.yaml, tag: 1}\n")
    assert store.import_file(good) == {"added": ["a"], "replaced": [], "skipped": ["living_light"]}
    assert store.import_file(good, replace_existing=True)["replaced"] == ["a", "living_light"]
    assert store.get("living_light").behavior == "behaviors/other.yaml"
    assert len(load_deployments_file(store.shipped)) == 15


@pytest.mark.parametrize("argv, message", [
    (["deploy", "show", "livng_light"], "no deployment named 'livng_light' in home 'default'; did you mean 'living_light'"),
    (["deploy", "add", "x", "--behavior", "behaviors/nope.yaml", "--tag", "1"], "behavior file 'behaviors/nope.yaml' "
     "not found"),
    (["deploy", "add", "x", "--behavior", "b.yaml", "--tag", "1", "--offset", "0", "0", "1O", "0", "0", "0",
      "--allow-missing"], "--offset Z: '1O' is not a number"),
    (["deploy", "add", "x", "--behavior", "b.yaml", "--tag", "77", "--allow-missing"], "tag id 77 is not a DICT_4X4_50"),
    (["deploy", "add", "x", "--behavior", "b.yaml", "--tag", "one", "--allow-missing"], "--tag: 'one' is not a whole"),
    (["deploy", "add", "x", "--behavior", "b.txt", "--tag", "1", "--allow-missing"], "is not a .yaml file"),
    (["deploy", "add", "2x", "--behavior", "b.yaml", "--tag", "1", "--allow-missing"], "deployment name '2x' is not"),
    (["deploy", "add", "fridge", "--behavior", "b.yaml", "--tag", "1", "--allow-missing"], "already exists"),
    (["deploy", "adjust", "fridge", "--dx", "25"], "offset z=-24.247 m is more than 3 m from the tag"),
    (["deploy", "adjust", "fridge"], "nothing to adjust"),
    (["deploy", "adjust", "fridge", "--dyaw", "nan"], "--dyaw: 'nan' is not a finite number"),
    (["deploy", "remove", "fridg"], "did you mean 'fridge'"),
    (["deploy", "list", "--home", "my home"], "home name 'my home' is not usable"),
])
def test_mistakes_get_one_line_errors_that_say_what_to_fix(capsys, argv: list[str], message: str):
    assert rosco(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1, err
    assert DeploymentStore("default").get("fridge").revision == 1      # nothing was written
