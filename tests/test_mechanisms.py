"""The home's mechanisms under real PyBullet physics: forces at their handles, nothing teleported.

The physics tests build the default home's walls and mechanisms.yaml (without people.yaml, so
they depend only on these kinds) in their own DIRECT client at 240 Hz and push with
`applyExternalForce` every step, as a gripper would. The layout tests look at the whole
default home: the stand-off poses in front of each mechanism are free, and every tag is seen
from there.
"""
from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterator

import cv2
import numpy as np
import pybullet as p
import pytest
import yaml

from sim_bridge.mechanisms import _shapes
from sim_bridge.world import WORLDS_DIR, Home, HomeFileError, mechanism_kinds

DT = 1.0 / 240.0
DEFAULT = WORLDS_DIR / "default"
SWITCHES = ["living_light", "kitchen_light", "bedroom_light", "living_rocker", "closet_rocker"]
# Where a PR2 stands to use each thing (base centre), and the doorways it drives through.
STAND_POSES = {
    "bedroom_drawers": (2.5, 6.8), "bedroom_light": (3.4, 4.65), "living_light": (4.35, 1.1),
    "living_rocker": (4.35, 2.9), "living_table": (1.4, 1.25), "kitchen_light": (5.65, 2.9),
    "fridge": (7.6, 1.3), "closet_door": (7.4, 3.35), "closet_button": (8.3, 3.35),
    "closet_rocker": (6.45, 3.35), "living_trash": (4.1, 3.55), "robot_start": (2.5, 2.0),
    "living_kitchen_doorway": (5.0, 2.0), "living_bedroom_doorway": (2.5, 4.0),
}
PR2_HALF_FOOTPRINT_M = 0.325


@dataclass(frozen=True)
class Push:
    """A force of `newtons` at a point of a link, along a direction of that link's frame."""

    body: int
    link: int
    point: tuple[float, float, float]
    direction: tuple[float, float, float]
    newtons: float


class World:
    def __init__(self, client: int, home: Home) -> None:
        self.client, self.home = client, home

    def step(self, seconds: float, push: Push | None = None,
             until: Callable[[], bool] | None = None) -> bool:
        """Step physics (and the home) for `seconds`; returns True if `until` became true."""
        c = self.client
        for _ in range(round(seconds / DT)):
            if push is not None:
                at = _shapes.link_point(c, push.body, push.link, push.point)
                way = _shapes.link_direction(c, push.body, push.link, push.direction)
                p.applyExternalForce(push.body, push.link, [push.newtons * v for v in way], at,
                                     p.WORLD_FRAME, physicsClientId=c)
            p.stepSimulation(physicsClientId=c)
            self.home.update(DT)
            if until is not None and until():
                return True
        return until is not None and until()

    def state(self, name: str) -> dict:
        return self.home.mechanisms[name].state()


def _connect() -> int:
    client = p.connect(p.DIRECT)
    p.setGravity(0, 0, -9.81, physicsClientId=client)
    p.setTimeStep(DT, physicsClientId=client)
    return client


def _home_file(tmp_path: Path, mechanisms: list[dict] | None = None) -> Path:
    """The default home's rooms and walls with its mechanisms.yaml (or the given entries) only."""
    spec = yaml.safe_load((DEFAULT / "home.yaml").read_text())
    if mechanisms is None:
        shutil.copy(DEFAULT / "mechanisms.yaml", tmp_path / "mechanisms.yaml")
        spec["include"] = ["mechanisms.yaml"]
    else:
        spec["include"] = []
        spec["mechanisms"] = mechanisms
    path = tmp_path / "home.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


@pytest.fixture
def world(tmp_path: Path) -> Iterator[World]:
    client = _connect()
    try:
        yield World(client, Home(client, _home_file(tmp_path)))
    finally:
        p.disconnect(client)


def drawer_pull(chest, drawer: str, newtons: float) -> Push:
    return Push(chest.body, chest.joints[drawer], chest.handles[drawer], (1, 0, 0), newtons)


def switch_press(switch, way: str, newtons: float) -> Push:
    return Push(switch.body, switch.JOINT, *switch.press_local[way], newtons)


def fridge_pull(fridge, newtons: float) -> Push:
    return Push(fridge.body, 0, fridge.handle_local, fridge.pull_local, newtons)


def door_push(door, newtons: float) -> Push:
    return Push(door.body, 0, door.handle_local, door.push_local, newtons)


def button_press(button, newtons: float) -> Push:
    return Push(button.body, 0, button.press_local, button.press_direction_local, newtons)


# -- drawers -----------------------------------------------------------------------------------
@pytest.mark.parametrize("drawer", ["top", "middle", "bottom"])
def test_drawer_stays_under_5n_and_slides_to_its_limit_under_15n(world: World, drawer: str) -> None:
    chest = world.home.mechanisms["bedroom_drawers"]

    def extension() -> float:
        return world.state("bedroom_drawers")[drawer]

    world.step(1.0, drawer_pull(chest, drawer, 5.0))
    assert extension() < 0.002
    assert world.step(1.0, drawer_pull(chest, drawer, 15.0),
                      until=lambda: extension() > chest.travel_m - 0.005)
    world.step(0.5, drawer_pull(chest, drawer, 15.0))       # pulled on against the stop
    assert extension() == pytest.approx(chest.travel_m, abs=0.005)
    world.step(1.0)
    assert extension() == pytest.approx(chest.travel_m, abs=0.005)
    assert max(v for k, v in world.state("bedroom_drawers").items() if k != drawer) < 0.002


# -- switches ----------------------------------------------------------------------------------
@pytest.mark.parametrize("name", SWITCHES)
def test_switch_is_bistable_and_switches_its_light(world: World, name: str) -> None:
    switch = world.home.mechanisms[name]
    room = world.home.room(switch.controls) if switch.controls else None
    lamp = switch.params.lamp                  # a rocker may switch a lamp of its room, not the ceiling light
    light = f"{room.name}/{lamp}" if lamp else room.name if room else None
    ceiling = room.light_on if room else None
    start = world.state(name)
    toward, back = ("off", "on") if start["on"] else ("on", "off")
    newtons = 2.0 * switch.detent_torque_nm / switch.press_arm_m

    # A small push (released before the centre) springs back.
    assert world.step(0.5, switch_press(switch, toward, newtons),
                      until=lambda: abs(switch.angle()) < 0.5 * switch.throw_rad)
    world.step(0.5)
    assert switch.angle() == pytest.approx(math.copysign(switch.throw_rad, start["angle_rad"]), abs=0.01)
    assert light is None or world.home.ground_truth()["lights"][light] == start["on"]

    # Past the centre it snaps to the other stop and stays there when released.
    for way, on in ((toward, not start["on"]), (back, start["on"])):
        sign = 1.0 if on else -1.0
        assert world.step(0.5, switch_press(switch, way, newtons), until=lambda: sign * switch.angle() > 0.02)
        world.step(1.0)
        assert world.state(name) == {"on": on, "angle_rad": pytest.approx(sign * switch.throw_rad, abs=0.01),
                                     **({"controls": room.name} if room else {}), **({"lamp": lamp} if lamp else {})}
        if light is not None:
            assert world.home.ground_truth()["lights"][light] == on
        if lamp:
            assert room.light_on == ceiling                 # the ceiling light is the other switch's


def test_switch_holds_against_a_push_below_its_detent(world: World) -> None:
    switch = world.home.mechanisms["living_light"]
    world.step(1.0, switch_press(switch, "off", 0.7 * switch.detent_torque_nm / switch.press_arm_m))
    assert world.state("living_light") == {"on": True, "angle_rad": pytest.approx(switch.throw_rad, abs=0.01),
                                           "controls": "living_room"}


# -- refrigerator ------------------------------------------------------------------------------
def test_fridge_latch_holds_30n_yields_to_45n_and_relatches(world: World) -> None:
    fridge = world.home.mechanisms["fridge"]

    def angle() -> float:
        return world.state("fridge")["door_angle_rad"]

    world.step(2.0, fridge_pull(fridge, 30.0))
    assert world.state("fridge")["latched"] and angle() < 0.01
    assert world.step(2.0, fridge_pull(fridge, 45.0), until=lambda: angle() > 0.3)
    world.step(1.0)                                   # released open, it stays open
    assert angle() > 0.3 and not world.state("fridge")["latched"]

    # Pushed nearly shut and released, the magnet pulls it in.
    assert world.step(3.0, fridge_pull(fridge, -10.0), until=lambda: angle() < 0.06)
    world.step(1.0)
    assert world.state("fridge")["latched"] and abs(angle()) < 0.01
    world.step(2.0, fridge_pull(fridge, 30.0))
    assert world.state("fridge")["latched"]


# -- locked door and push button ---------------------------------------------------------------
def test_door_opens_only_after_the_button_is_pressed(world: World) -> None:
    door = world.home.mechanisms["closet_door"]
    button = world.home.mechanisms["closet_button"]

    world.step(2.0, door_push(door, 60.0))
    assert world.state("closet_door") == {"angle_rad": pytest.approx(0.0, abs=0.01), "locked": True}
    world.step(0.5, button_press(button, 0.5 * button.spring_force_n))    # too light a touch
    assert not world.state("closet_button")["pressed"] and world.state("closet_door")["locked"]

    assert world.step(0.5, button_press(button, 2.0 * button.spring_force_n),
                      until=lambda: world.state("closet_button")["pressed"])
    assert not world.state("closet_door")["locked"]
    world.step(0.5)                                   # momentary: it springs back out
    assert not world.state("closet_button")["pressed"]

    assert world.step(2.0, door_push(door, 20.0), until=lambda: world.state("closet_door")["angle_rad"] > 0.3)
    assert not world.state("closet_door")["locked"]


# -- furniture and objects ---------------------------------------------------------------------
def test_object_rests_on_the_table_and_falls_into_the_trash_can(world: World) -> None:
    body = next(b for b, n in world.home.graspable.items() if n == "pill_box")
    world.step(1.0)
    assert world.state("living_table") == {"on_top": ["pill_box"]}
    assert world.state("pill_box")["xyz"][2] == pytest.approx(0.74 + 0.06, abs=0.003)
    bin_xyz = world.home.mechanisms["living_trash"].pose.xyz
    p.resetBasePositionAndOrientation(body, [bin_xyz[0], bin_xyz[1], 0.8], [0, 0, 0, 1],
                                      physicsClientId=world.client)   # dropped from a gripper
    world.step(1.5)
    assert world.state("living_trash") == {"contents": ["pill_box"]}
    assert world.state("living_table") == {"on_top": []}


# -- the default home --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def default_home() -> Iterator[Home]:
    """The whole default home (people and tags included), for tests that only look at it."""
    client = _connect()
    try:
        yield Home(client, "default")
    finally:
        p.disconnect(client)


def _my_entries() -> list[dict]:
    return yaml.safe_load((DEFAULT / "mechanisms.yaml").read_text())["mechanisms"]


def test_default_home_builds_and_every_mechanism_reports_its_state(default_home: Home) -> None:
    truth = default_home.ground_truth()
    entries = _my_entries()
    names = [e["name"] for e in entries] + [a["name"] for e in entries
                                            for a in e.get("attached", []) if a["kind"] == "graspable"]
    assert set(names) <= set(truth)
    assert all(default_home.mechanisms[name].state() for name in names)
    assert {m.kind for m in default_home.mechanisms.values()} >= {
        "chest_of_drawers", "light_switch", "rocker_switch", "refrigerator", "locked_door",
        "push_button", "table", "trash_can", "graspable"}
    assert truth["bedroom_drawers"] == {"top": 0.0, "middle": 0.0, "bottom": 0.0}
    assert truth["fridge"] == {"door_angle_rad": 0.0, "latched": True}
    assert truth["closet_door"] == {"angle_rad": 0.0, "locked": True}
    assert truth["closet_button"] == {"pressed": False}
    for name in SWITCHES:         # a switch wired to a room's light says which room, and which lamp
        assert set(truth[name]) == {"on", "angle_rad", "controls"} | ({"lamp"} if "rocker" in name else set())
    assert (truth["closet_rocker"]["controls"], truth["closet_rocker"]["lamp"]) == ("kitchen", "counter_lamp")
    assert truth["lights"]["living_room/floor_lamp"] is False and truth["lights"]["kitchen/counter_lamp"] is False
    assert truth["lights"]["living_room"] == truth["living_light"]["on"]
    assert set(truth["pill_box"]) == {"xyz"} and "pill_box" in default_home.graspable.values()
    json.dumps(truth)                                  # plain values, ready for a ground-truth channel


def test_stand_poses_and_doorways_are_free_for_a_pr2(default_home: Home) -> None:
    c = default_home.client
    half = [PR2_HALF_FOOTPRINT_M, PR2_HALF_FOOTPRINT_M, 0.7]
    probe = p.createMultiBody(0, p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c),
                              physicsClientId=c)
    try:
        others = [b for b in range(p.getNumBodies(physicsClientId=c))
                  if b not in (probe, default_home.floor)]
        blocked = {}
        for where, (x, y) in STAND_POSES.items():
            p.resetBasePositionAndOrientation(probe, [x, y, 0.72], [0, 0, 0, 1], physicsClientId=c)
            hits = [b for b in others if p.getClosestPoints(probe, b, 0.0, physicsClientId=c)]
            if hits:
                blocked[where] = hits
        assert blocked == {}
    finally:
        p.removeBody(probe, physicsClientId=c)


def test_every_tag_is_seen_from_its_mechanisms_stand_pose(default_home: Home) -> None:
    """Tags are unique, 0..N-1, and hidden neither by their surface nor by their mechanism."""
    c = default_home.client
    detector = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50))
    tags = [(e["name"], i, a["params"]["id"]) for e in _my_entries()
            for i, a in enumerate(e.get("attached", [])) if a["kind"] == "aruco_tag"]
    assert sorted(tag_id for _, _, tag_id in tags) == list(range(len(tags)))
    assert {name for name, _, _ in tags} == {e["name"] for e in _my_entries()}
    projection = p.computeProjectionMatrixFOV(49.1, 640 / 480, 0.05, 20.0)   # the head camera's
    unseen = []
    for owner, index, tag_id in tags:
        x, y = STAND_POSES[owner]
        tag = default_home.mechanisms[f"{owner}_aruco_tag_{index}"].pose.xyz
        view = p.computeViewMatrix([x, y, 1.3], tag, [0, 0, 1])
        rgba = p.getCameraImage(640, 480, view, projection, renderer=p.ER_TINY_RENDERER,
                                physicsClientId=c)[2]
        rgb = np.reshape(rgba, (480, 640, 4))[:, :, :3].astype(np.uint8)
        _, ids, _ = detector.detectMarkers(cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY))
        if ids is None or tag_id not in ids.flatten():
            unseen.append((owner, tag_id))
    assert unseen == []


@pytest.mark.parametrize("entry, field, message", [
    ({"name": "s", "kind": "light_switch", "params": {"style": "dimmer"}}, "params.style",
     "must be one of 'toggle', 'big_toggle' or 'paddle', got 'dimmer'"),
    ({"name": "s", "kind": "light_switch", "params": {"controls": "attic"}}, "params.controls",
     "the home has no room 'attic'; name one of its rooms: living_room, kitchen, bedroom, closet"),
    ({"name": "b", "kind": "push_button", "params": {"unlocks": "nothing"}}, "params.unlocks",
     "no mechanism named 'nothing' is declared before the button; declare a lockable mechanism"),
    ({"name": "c", "kind": "chest_of_drawers", "params": {"drawers": [{"name": "a", "handle": "rope"}]}},
     "params.drawers[1].handle", "must be one of 'bar', 'knob' or 'lip', got 'rope'"),
    ({"name": "c", "kind": "chest_of_drawers", "params": {"drawers": [{"name": "a"}, {"name": "a"}]}},
     "params.drawers[2].name", "a second drawer named 'a'; give each drawer its own name"),
    ({"name": "c", "kind": "chest_of_drawers", "params": {"travel_m": 0.5}}, "params.travel_m",
     "a drawer 0.412 m deep (a chest 0.45 m deep) cannot slide out 0.5 m; give at most 0.382"),
    ({"name": "f", "kind": "refrigerator", "params": {"latch_force_n": -3}}, "params.latch_force_n",
     "must be a number > 0, got -3; set it to the force in N at the handle"),
    ({"name": "f", "kind": "refrigerator", "params": {"latch_force_n": "strong"}}, "params.latch_force_n",
     "must be a number, got 'strong'; set it to the force in N"),
    ({"name": "f", "kind": "refrigerator", "params": {"latch_forse_n": 40}}, "params.latch_forse_n",
     "unknown field; did you mean 'latch_force_n'?"),
    ({"name": "f", "kind": "refrigerator", "params": {"hinge_friction_nm": float("nan")}},
     "params.hinge_friction_nm", "must be a finite number (not .nan or .inf), got .nan"),
    ({"name": "t", "kind": "table", "params": {"size_m": [1, 2]}}, "params.size_m",
     "must have at least 3 items, got 2; set it to the table's"),
    ({"name": "t", "kind": "table", "pose": {"xyz": [0, 0, float("inf")]}}, "pose.xyz[3]",
     "must be a finite number"),
    ({"name": "a", "kind": "aruco_tag", "params": {"id": 50, "size_m": 0.1}}, "params.id",
     "must be 0..49 for DICT_4X4_50, got 50"),
    ({"name": "a", "kind": "aruco_tag", "params": {"id": 3, "size_m": 0.1, "dictionary": "DICT_4x4_50"}},
     "params.dictionary", "OpenCV has no ArUco dictionary 'DICT_4x4_50'; did you mean 'DICT_4X4_50'?"),
    ({"name": "a", "kind": "aruco_tag"}, "params", "is missing; give the aruco_tag's parameters, at least id, size_m"),
    ({"name": "p", "kind": "seated_person", "params": {"length_m": 0.5}}, "params.length_m",
     "must be a number >= 1, got 0.5"),
    ({"name": "g", "kind": "graspable", "params": {"rgba": [1, 0, 0, 2]}}, "params.rgba[4]",
     "must be a number <= 1, got 2"),
    ({"name": "l", "kind": "lamp"}, "kind", "unknown kind 'lamp'; known kinds: aruco_tag, chest_of_drawers"),
    ({"name": "l", "kind": "light_swich"}, "kind", "unknown kind 'light_swich'; did you mean 'light_switch'?"),
    ({"name": "l", "kind": "table", "pos": {"xyz": [0, 0, 0]}}, "pos", "unknown field; did you mean 'pose'?"),
    ({"name": "lights", "kind": "table"}, "name", "'lights' is reserved"),
])
def test_bad_entries_name_the_file_the_mechanism_and_the_field(tmp_path: Path, entry: dict, field: str,
                                                               message: str) -> None:
    client = _connect()
    try:
        path = _home_file(tmp_path, [entry])
        expected = (f"^{re.escape(str(path))}:\\d+: "
                    + re.escape(f"mechanism '{entry['name']}': field '{field}': {message}"))
        with pytest.raises(HomeFileError, match=expected) as raised:
            Home(client, path)
        assert len(raised.value.problems) == 1, raised.value.problems
    finally:
        p.disconnect(client)


def _write(folder: Path, name: str, text: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(textwrap.dedent(text).lstrip())
    return path


def _problems(path: Path) -> list[str]:
    client = _connect()
    try:
        with pytest.raises(HomeFileError) as raised:
            Home(client, path)
    finally:
        p.disconnect(client)
    return [problem.removeprefix(f"{path.parent}/") for problem in raised.value.problems]


def test_every_problem_of_the_home_files_is_reported_at_once_with_its_line(tmp_path: Path) -> None:
    """Both passes (files, then each kind's params) and the names across files, in file order."""
    home = _write(tmp_path / "home", "home.yaml", """
        format: 1
        floor: {size: [9.0, -8.0]}
        rooms:
          - {name: kitchen, bounds: [0, 0, 5, 4], light: true}
        wals: []
        include: [more.yaml, ../outside.yaml]
        mechanisms:
          - name: fridge
            kind: refrigerator
            pose: {xyz: [1, 2, .nan]}
            params: {latch_force_n: -40, door_mass_kg: heavy}
            attached:
              - {kind: aruco_tag, params: {id: 70, size_m: 0.1}}
          - name: lamp
            kind: lamp
          - kind: table
          - name: switch
            kind: rocker_switch
            params: {on: true, controls: attic}
        """)
    _write(tmp_path / "home", "more.yaml", """
        mechanisms:
          - name: fridge
            kind: table
          - name: button
            kind: push_button
            params: {unlocks: fridge, trigger_fraction: 1.5}
        """)
    _write(tmp_path, "outside.yaml", "mechanisms: []\n")
    folder = tmp_path / "home"
    kinds = ", ".join(sorted(mechanism_kinds()))
    assert _problems(home) == [
        "home.yaml:2: field 'floor.size[2]': must be a number > 0, got -8.0",
        "home.yaml:4: room 'kitchen': field 'light': unknown field; did you mean 'light_on'?",
        "home.yaml:5: field 'wals': unknown field; did you mean 'walls'?",
        f"home.yaml:6: field 'include[2]': '../outside.yaml' is outside the home's folder {folder}; put the "
        "file in that folder and give its path relative to it",
        "home.yaml:10: mechanism 'fridge': field 'pose.xyz[3]': must be a finite number (not .nan or .inf), "
        "got .nan",
        "home.yaml:11: mechanism 'fridge': field 'params.door_mass_kg': must be a number, got 'heavy'; set it "
        "to the door's mass in kg",
        "home.yaml:11: mechanism 'fridge': field 'params.latch_force_n': must be a number > 0, got -40; set it "
        "to the force in N at the handle, perpendicular to the door, that breaks the latch",
        "home.yaml:13: mechanism 'fridge_aruco_tag_0': field 'params.id': must be 0..49 for DICT_4X4_50, got 70; "
        "give an id of that dictionary",
        f"home.yaml:15: mechanism 'lamp': field 'kind': unknown kind 'lamp'; known kinds: {kinds}",
        "home.yaml:16: mechanisms[3]: field 'name': is missing; give the mechanism's name, unique in the home",
        "home.yaml:19: YAML reads this key as true (unquoted on, off, yes, no, y and n are true or false); put "
        "the key in quotes, e.g. \"on\": false",
        "home.yaml:19: mechanism 'switch': field 'params.controls': the home has no room 'attic'; name one of "
        "its rooms: kitchen",
        f"more.yaml:2: mechanism 'fridge': field 'name': the name is already used by the mechanism at "
        f"{home}:8; give each mechanism its own name",
        "more.yaml:6: mechanism 'button': field 'params.unlocks': 'fridge' is a refrigerator, which cannot be "
        "unlocked; declare a lockable mechanism (e.g. a locked_door) before the button",
        "more.yaml:6: mechanism 'button': field 'params.trigger_fraction': must be a number <= 1, got 1.5; set "
        "it to the part (0..1] of its travel past which the button is pressed",
    ]


@pytest.mark.parametrize("text, message", [
    ("format: 1\nname: a\nname: b\n", "home.yaml:3: key 'name' appears twice in the same mapping (lines 2 and 3); "
                                      "keep only one"),
    ("format: 1\nrooms:\n  - {name: a, bounds: [0, 0, 1, 1], name: b}\n",
     "home.yaml:3: key 'name' appears twice in the same mapping"),
    ("format: 2\n", "home.yaml:1: field 'format': must be one of 1, got 2"),
    ("name: x\n", "home.yaml:1: field 'format': is missing; give the file format: 1"),
    ("# nothing\n", "home.yaml:1: the file has only comments, no data"),
    ("format: 1\ninclude: [/etc/hostname]\n", "home.yaml:2: field 'include[1]': '/etc/hostname' is outside the "
                                              "home's folder"),
    ("format: 1\ninclude: [home.yaml]\n", "home.yaml:2: field 'include[1]': the home file includes itself"),
    ("format: 1\nwalls:\n  - {from: [0, 0], to: [1, .inf]}\n", "home.yaml:3: field 'walls[1].to[2]': must be a "
                                                               "finite number"),
    # Items are counted from 1, also where an entry without a name is named by its position.
    ("format: 1\nmechanisms:\n  - {kind: table}\n", "home.yaml:3: mechanisms[1]: field 'name': is missing"),
    ("format: 1\nmechanisms:\n  - name: t\n    kind: table\n    attached:\n      - {name: '', kind: graspable}\n",
     "home.yaml:6: mechanism 't': attached[1]: field 'name': the name is empty"),
    ("format: 1\nrooms:\n  - {name: a, bounds: [1, 0, 0, 1]}\n", "home.yaml:3: room 'a': field 'bounds': "
                                                                 "[1.0, 0.0, 0.0, 1.0] is an empty rectangle"),
])
def test_bad_home_files_say_the_line_and_what_to_do(tmp_path: Path, text: str, message: str) -> None:
    problems = _problems(_write(tmp_path, "home.yaml", text))
    assert len(problems) == 1 and problems[0].startswith(message), problems


def test_an_included_file_is_checked_like_the_home_file(tmp_path: Path) -> None:
    home = _write(tmp_path, "home.yaml", "format: 1\ninclude: [parts/more.yaml, parts/dup.yaml]\n")
    _write(tmp_path / "parts", "more.yaml", "mechanisms:\n  - {name: t, kind: table, colour: red}\n")
    _write(tmp_path / "parts", "dup.yaml", "mechanisms:\n  - name: t\n    kind: table\n    kind: table\n")
    assert _problems(home) == [
        "parts/more.yaml:2: mechanism 't': field 'colour': unknown field; allowed fields: name, kind, pose, "
        "params, attached",
        "parts/dup.yaml:4: key 'kind' appears twice in the same mapping (lines 3 and 4); keep only one",
    ]


def test_every_kind_declares_its_params_with_what_to_give() -> None:
    """A kind's Params is all a home file's author needs: each field says what it is (and its unit)."""
    for kind, cls in mechanism_kinds().items():
        undescribed = [name for name, info in cls.Params.model_fields.items() if not info.description]
        assert undescribed == [], kind


def test_the_simulator_refuses_a_bad_home_file_in_one_message(tmp_path: Path) -> None:
    home = _write(tmp_path, "home.yaml", "format: 1\nmechanisms:\n  - {name: t, kind: tabel}\n"
                                         "  - {name: t, kind: table}\n")
    run = subprocess.run([sys.executable, "-m", "sim_bridge", "--home", str(home), "--rtf", "max"],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 2
    assert "Traceback" not in run.stderr
    errors = [line for line in run.stderr.splitlines() if line.startswith("sim_bridge: error: ")]
    assert errors == [
        f"sim_bridge: error: {home}:3: mechanism 't': field 'kind': unknown kind 'tabel'; did you mean 'table'? "
        f"known kinds: {', '.join(sorted(mechanism_kinds()))}",
        f"sim_bridge: error: {home}:4: mechanism 't': field 'name': the name is already used by the mechanism at "
        f"{home}:3; give each mechanism its own name",
    ]
