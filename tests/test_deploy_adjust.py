"""`rosco deploy adjust` in a person's words: forward, left, up as the robot facing the tag sees
them (up is gravity's), however the tag hangs, stored in the tag's axes; the tag poses the
default home ships; the store's upgrade to them; the site's rooms and named poses; what the
executive says when a deployment's tag is not in view."""
from __future__ import annotations

import math
import sqlite3

import numpy as np
import pybullet as p
import pytest
from scipy.spatial.transform import Rotation

import homes
from homes.deployments import (SCHEMA_VERSION, Deployment, DeploymentStore, Offset, load_deployments_file,
                               tag_not_in_view, task_frame, view_axes)
from rosco.cli import main as rosco
from rosco.frames import Transform
from sim_bridge.world import Home

OFFSET = Offset((0.1, -0.2, 0.05), (10.0, -30.0, 5.0))     # any offset: the moves must not depend on it


def wall_tag(facing_deg: float, in_plane_deg: float = 0.0, tilt_deg: float = 0.0) -> Offset:
    """A tag whose face looks toward `facing_deg` on the map (z out of it), tilted back by tilt_deg,
    printed turned by in_plane_deg about its own z."""
    facing = Rotation.from_euler("z", facing_deg, degrees=True)
    upright = Rotation.from_matrix(np.column_stack([[0, 1, 0], [0, 0, 1], [1, 0, 0]]))   # x right, y up, z out (+x)
    tilt = Rotation.from_euler("y", -tilt_deg, degrees=True)
    rotation = facing * tilt * upright * Rotation.from_euler("z", in_plane_deg, degrees=True)
    return Offset.of(Transform(np.array([3.0, 2.0, 1.2]), rotation))


def world_pose(tag: Offset, deployment: Deployment) -> Transform:
    return task_frame(tag.transform(), deployment)


TAGS = {
    "facing east": wall_tag(0.0),
    "facing north": wall_tag(90.0),
    "facing west": wall_tag(180.0),
    "facing south-west": wall_tag(-135.0),
    "printed sideways": wall_tag(30.0, in_plane_deg=90.0),
    "printed upside down": wall_tag(-60.0, in_plane_deg=180.0),
    "tilted back 30 deg": wall_tag(45.0, tilt_deg=30.0),
    "flat on a table": Offset((1.0, 1.0, 0.75), (0.0, 0.0, 70.0)),
}


@pytest.mark.parametrize("name", TAGS)
def test_dz_moves_the_task_frame_up_by_gravity_however_the_tag_hangs(name: str, capsys):
    store = DeploymentStore("default")
    tag = TAGS[name]
    before = store.add(Deployment("nudged", "behaviors/light_switch.yaml", 3, OFFSET, tag_pose=tag))
    assert rosco(["deploy", "adjust", "nudged", "--dz", "0.01"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "adjusted 'nudged': moved the task frame 1.0 cm up"
    assert out[1].startswith("  stored offset, in tag 3's axes (x to the marker's right, y to its top, z out of it)")
    after = store.get("nudged")
    moved = world_pose(tag, after).translation - world_pose(tag, before).translation
    assert moved == pytest.approx([0.0, 0.0, 0.01], abs=1e-9)
    turned = world_pose(tag, after).rotation * world_pose(tag, before).rotation.inv()
    assert turned.magnitude() == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("name", [n for n in TAGS if n != "flat on a table"])
def test_forward_is_into_the_tag_left_is_the_robots_left_and_yaw_turns_about_up(name: str):
    """The robot stands in front of the tag facing it: forward is the tag's face normal, inward and
    level; left is up x forward; dyaw turns the task frame about gravity's up, in place."""
    store = DeploymentStore("default")
    tag = TAGS[name]
    store.add(Deployment("nudged", "behaviors/light_switch.yaml", 3, OFFSET, tag_pose=tag))
    start = world_pose(tag, store.get("nudged"))
    into = -tag.transform().rotation.apply([0.0, 0.0, 1.0])
    forward = np.array([into[0], into[1], 0.0]) / np.hypot(into[0], into[1])
    left = np.cross([0.0, 0.0, 1.0], forward)
    _, after = store.adjust("nudged", (0.02, 0.0, 0.0), (0.0, 0.0, 0.0), axes="view")
    assert world_pose(tag, after).translation - start.translation == pytest.approx(0.02 * forward, abs=1e-9)
    _, after = store.adjust("nudged", (-0.02, 0.03, 0.0), (0.0, 0.0, 0.0), axes="view")
    assert world_pose(tag, after).translation - start.translation == pytest.approx(0.03 * left, abs=1e-9)
    _, turned = store.adjust("nudged", (0.0, 0.0, 0.0), (0.0, 0.0, 10.0), axes="view")
    change = world_pose(tag, turned).rotation * world_pose(tag, after).rotation.inv()
    assert change.as_rotvec() == pytest.approx([0.0, 0.0, math.radians(10.0)], abs=1e-9)   # about up, to the left
    assert world_pose(tag, turned).translation == pytest.approx(world_pose(tag, after).translation, abs=1e-9)


def test_a_flat_tag_is_read_like_a_page_and_the_view_axes_are_a_rotation():
    flat = TAGS["flat on a table"].transform().rotation
    axes = flat * view_axes(flat)          # the view axes on the map
    assert axes.apply([0.0, 0.0, 1.0]) == pytest.approx([0.0, 0.0, 1.0])
    assert axes.apply([1.0, 0.0, 0.0]) == pytest.approx(flat.apply([0.0, 1.0, 0.0]))   # along the print's top
    for tag in TAGS.values():
        matrix = view_axes(tag.transform().rotation).as_matrix()
        assert np.linalg.det(matrix) == pytest.approx(1.0) and matrix.T @ matrix == pytest.approx(np.eye(3))


def test_every_move_and_turn_is_said_in_the_robots_words(capsys):
    DeploymentStore("default").add(Deployment("nudged", "behaviors/light_switch.yaml", 3, OFFSET,
                                              tag_pose=TAGS["facing east"]))
    assert rosco(["deploy", "adjust", "nudged", "--dx", "-0.02", "--dy", "0.005", "--dz", "-0.001",
                  "--dyaw", "-5"]) == 0
    assert capsys.readouterr().out.splitlines()[0] == (
        "adjusted 'nudged': moved the task frame 2.0 cm back (toward the robot) and 0.5 cm left and 0.1 cm down, "
        "turned it 5.0° to the right")
    assert rosco(["deploy", "adjust", "nudged", "--droll", "3", "--dpitch", "-2"]) == 0
    assert capsys.readouterr().out.splitlines()[0] == (
        "adjusted 'nudged': rolled the task frame 3.0° clockwise as the robot sees it, "
        "tipped it 2.0° with its top toward the robot")


def test_without_a_known_tag_pose_and_no_set_adjust_says_what_to_do_and_writes_nothing(capsys):
    store = DeploymentStore("default")
    store.add(Deployment("unseen", "behaviors/light_switch.yaml", 3, OFFSET))
    assert rosco(["deploy", "adjust", "unseen", "--dz", "0.01"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    assert "deployment 'unseen' does not know how tag 3 is mounted yet" in err
    assert "no base answered" in err and "`rosco launch default`" in err
    assert "`rosco sim place X,Y,YAW_DEG`" in err and "`rosco where`" in err
    assert store.get("unseen").revision == 1
    with pytest.raises(homes.deployments.DeploymentError, match="does not know its tag's pose on the map"):
        store.adjust("unseen", (0.0, 0.0, 0.01), (0.0, 0.0, 0.0), axes="view")


def test_the_shipped_tag_poses_are_where_the_tags_are():
    """The seed's tag poses came from perception's looks (`rosco where --json`); the world agrees."""
    client = p.connect(p.DIRECT)
    try:
        home = Home(client, "default")
        truth = {m.state()["id"]: m.state() for m in home.mechanisms.values() if m.kind == "aruco_tag"}
    finally:
        p.disconnect(client)
    shipped = load_deployments_file(homes.deployments_seed("default"))
    for deployment in shipped:
        seen, true = deployment.tag_pose.transform(), Transform.from_xyz_quat(truth[deployment.tag_id]["xyz"],
                                                                              truth[deployment.tag_id]["quat"])
        assert np.linalg.norm(seen.translation - true.translation) < 0.02, deployment.name
        assert math.degrees((seen.rotation.inv() * true.rotation).magnitude()) < 1.0, deployment.name
    assert all(d.tag_pose == s.tag_pose for d, s in zip(DeploymentStore("default").list(),
                                                         sorted(shipped, key=lambda d: d.name)))


V1_SCHEMA = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE deployments (name TEXT PRIMARY KEY, behavior TEXT NOT NULL, tag_id INTEGER NOT NULL,
    x REAL NOT NULL, y REAL NOT NULL, z REAL NOT NULL, roll REAL NOT NULL, pitch REAL NOT NULL, yaw REAL NOT NULL,
    note TEXT NOT NULL, revision INTEGER NOT NULL, updated TEXT NOT NULL);
CREATE TABLE history (id INTEGER PRIMARY KEY AUTOINCREMENT, name TEXT NOT NULL, revision INTEGER NOT NULL,
    at TEXT NOT NULL, change TEXT NOT NULL, x REAL NOT NULL, y REAL NOT NULL, z REAL NOT NULL,
    roll REAL NOT NULL, pitch REAL NOT NULL, yaw REAL NOT NULL);
INSERT INTO meta VALUES ('schema', '1'), ('home', 'default');
INSERT INTO deployments VALUES ('living_light', 'behaviors/light_switch.yaml', 1, -0.13, -0.1, -0.002, -90, -90, 0,
    '', 1, '2026-01-01T00:00:00+00:00'),
    ('moved_tag', 'behaviors/light_switch.yaml', 5, 0, 0, 0, 0, 0, 0, '', 1, '2026-01-01T00:00:00+00:00'),
    ('fridge', 'behaviors/open_fridge.yaml', 9, 0, 0, 0, 0, 0, 0, '', 1, '2026-01-01T00:00:00+00:00');
INSERT INTO history (name, revision, at, change, x, y, z, roll, pitch, yaw) VALUES
    ('living_light', 1, '2026-01-01T00:00:00+00:00', 'import', -0.13, -0.1, -0.002, -90, -90, 0),
    ('moved_tag', 1, '2026-01-01T00:00:00+00:00', 'add', 0, 0, 0, 0, 0, 0),
    ('fridge', 1, '2026-01-01T00:00:00+00:00', 'add', 0, 0, 0, 0, 0, 0);
"""


def test_a_store_of_the_first_schema_is_upgraded_and_its_shipped_deployments_learn_their_tag_poses():
    store = DeploymentStore("default")
    store.path.parent.mkdir(parents=True)
    db = sqlite3.connect(store.path)
    db.executescript(V1_SCHEMA)
    db.close()
    seed = {d.name: d for d in load_deployments_file(store.shipped)}
    assert store.get("living_light").tag_pose == seed["living_light"].tag_pose     # a reader upgrades it
    assert store.get("moved_tag").tag_pose is None and store.get("fridge").tag_pose is None   # not the seed's tag
    assert [c.revision for c in store.history("living_light")] == [1]
    db = sqlite3.connect(store.path)
    assert db.execute("SELECT value FROM meta WHERE key = 'schema'").fetchone() == (str(SCHEMA_VERSION),)
    db.close()


def test_the_executive_says_how_to_bring_a_tag_into_view():
    shipped = DeploymentStore("default").get("living_light")
    assert tag_not_in_view(shipped, "default") == (
        "deployment 'living_light': tag 1 is not in view: put the robot where its head camera sees tag 1: on the "
        "simulator `rosco sim place living_light` puts it in front of it; `rosco where` shows what the robot "
        "sees now")
    mine = Deployment("my_drawer", "behaviors/open_drawer.yaml", 12, Offset())
    assert "`rosco sim place X,Y,YAW_DEG` puts it where you say" in tag_not_in_view(mine, "default")
    assert "`rosco sim place X,Y,YAW_DEG`" in tag_not_in_view(shipped, "a_home_without_site_data")


def test_the_site_names_a_parking_pose_per_deployment_and_its_rooms_are_the_worlds():
    site = homes.site("default")
    assert {d.name for d in load_deployments_file(homes.deployments_seed("default"))} <= set(site.robot_start.poses)
    client = p.connect(p.DIRECT)
    try:
        world_rooms = {room.name: list(room.bounds) for room in Home(client, "default").rooms}
    finally:
        p.disconnect(client)
    assert site.rooms == world_rooms
    assert site.room_at(2.5, 6.2) == "bedroom" and site.room_at(7.4, 1.2) == "kitchen"
    assert site.room_at(-1.0, 2.0) is None


def test_a_misspelt_pose_name_gets_a_did_you_mean():
    with pytest.raises(homes.UserError, match=r"pose 'bedroom_drawrs': give x,y,yaw_deg .*; did you mean "
                                              r"'bedroom_drawers', 'bedroom_drawers_open', 'bedroom_drawers_reach'"):
        homes.site("default").start_pose("bedroom_drawrs", "pose 'bedroom_drawrs'")
