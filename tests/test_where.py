"""`rosco where` and `rosco sim place` on a launched set (sim_bridge, robot_state, base,
perception): a placed robot is where the base's estimate and the simulator's ground truth say,
in the right room, seeing the tag in front of it; `deploy add` keeps the pose perception saw of
its tag. Without a set, or with a bad pose, one clear line and exit 2."""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any, Iterator

import numpy as np
import pytest

from homes import deployments_seed
from homes.deployments import DeploymentStore, load_deployments_file
from lcmtypes import ground_truth_t
from rosco.bus import Bus
from rosco.cli import main as rosco
from rosco.clock import Clock
from services.base.client import BaseClient
from services.where import yaw_of
from tests.support import Processes, free_udpm_url, wait_for

NAVIGATION_ERROR_M, NAVIGATION_ERROR_DEG = 0.05, 3.0      # the base's goal tolerance (docs/base.md)


@dataclass
class Set:
    env: dict[str, str]
    truth: list[ground_truth_t]

    def true_pose_after(self, utime: int) -> tuple[float, float, float]:
        assert wait_for(lambda: self.truth and self.truth[-1].header.utime > utime, 10), "no ground truth"
        pose = self.truth[-1].robot_pose
        return pose.position[0], pose.position[1], yaw_of(pose.orientation)


@pytest.fixture(scope="module")
def launched(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Set]:
    # A calibrated camera: the tag poses `rosco where` reports are checked to 2 cm against the truth.
    env = {"LCM_DEFAULT_URL": free_udpm_url(), "ROSCO_HOME": str(tmp_path_factory.mktemp("rosco_home")),
           "ROSCO_CAMERA_ERRORS": "0"}
    processes = Processes()
    try:
        for module in ("sim_bridge", "services.robot_state", "services.base", "services.perception"):
            processes.python("-m", module, *(["--rtf", "2"] if module == "sim_bridge" else []), env=env)
        with Bus("where-test", env["LCM_DEFAULT_URL"]) as bus:
            truth: list[ground_truth_t] = []
            bus.subscribe("sim/ground_truth", ground_truth_t, truth.append)
            base = BaseClient(bus, Clock(bus))
            assert base.wait_for_estimate(lambda m: m.localized, 90), "the base never localized"
            base.close()
            yield Set(env, truth)
    finally:
        processes.stop_all()


@pytest.fixture
def on_the_set(launched: Set, monkeypatch: pytest.MonkeyPatch) -> Set:
    for name, value in launched.env.items():
        monkeypatch.setenv(name, value)
    return launched


def where(capsys: pytest.CaptureFixture) -> dict[str, Any]:
    capsys.readouterr()
    assert rosco(["where", "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def assert_at(report: dict[str, Any], x: float, y: float, yaw_deg: float) -> None:
    pose = report["pose"]
    assert math.hypot(pose["x"] - x, pose["y"] - y) < NAVIGATION_ERROR_M, pose
    assert abs((pose["yaw_deg"] - yaw_deg + 180) % 360 - 180) < NAVIGATION_ERROR_DEG, pose
    assert pose["localized"] and pose["frame"] == "map"


def test_placed_at_a_named_pose_the_robot_is_there_in_its_room_and_sees_its_tag(on_the_set: Set, capsys):
    since = on_the_set.truth[-1].header.utime
    assert rosco(["sim", "place", "bedroom_drawers"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == ("placed the robot at bedroom_drawers (x 2.500 m, y 6.200 m, yaw 90.0 deg); "
                      "the base localized there")
    assert out[1].startswith("on the map: x 2.5") and "the base's estimate" in out[1]
    assert out[2] == "room:       bedroom"
    assert out[3].startswith("in view:    tag 0 at ") and \
        out[3].endswith(" m: deployments bedroom_drawers, bedroom_drawers_middle, "
                        "bedroom_drawers_middle_open, bedroom_drawers_open")
    x, y, yaw = on_the_set.true_pose_after(since)
    assert math.hypot(x - 2.5, y - 6.2) < 0.005 and abs(math.degrees(yaw) - 90.0) < 0.5   # the simulator put it there
    report = where(capsys)
    assert_at(report, 2.5, 6.2, 90.0)
    assert report["room"] == "bedroom"
    assert [(t["id"], t["deployments"]) for t in report["tags"]] == [
        (0, ["bedroom_drawers", "bedroom_drawers_middle", "bedroom_drawers_middle_open", "bedroom_drawers_open"])]


def test_a_named_pose_turns_the_head_as_a_start_there_would(on_the_set: Set, capsys):
    """person: the head turned down to the couch's tag; living_light: the head straight again."""
    assert rosco(["sim", "place", "person"]) == 0
    assert 20 in [t["id"] for t in where(capsys)["tags"]]
    assert rosco(["sim", "place", "living_light"]) == 0
    report = where(capsys)
    assert_at(report, 2.5, 2.0, 0.0)
    assert {1, 4} <= {t["id"] for t in report["tags"]} and report["room"] == "living_room"


def test_placed_at_x_y_yaw_the_robot_is_there(on_the_set: Set, capsys):
    assert rosco(["sim", "place", "6.6,2.9,180"]) == 0
    assert "placed the robot at 6.6,2.9,180 (x 6.600 m, y 2.900 m, yaw 180.0 deg)" in capsys.readouterr().out
    report = where(capsys)
    assert_at(report, 6.6, 2.9, 180.0)
    assert report["room"] == "kitchen" and [t["deployments"] for t in report["tags"]] == [["kitchen_light"]]


def test_where_says_when_no_tag_is_in_view(on_the_set: Set, capsys):
    assert rosco(["sim", "place", "1.5,6.0,180"]) == 0        # the bedroom's bare west wall
    capsys.readouterr()
    assert rosco(["where"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[1:] == ["room:       bedroom", "in view:    no tag in view"]


def test_deploy_add_keeps_the_pose_perception_saw_of_its_tag_and_adjust_uses_it(on_the_set: Set, capsys):
    assert rosco(["sim", "place", "living_rocker"]) == 0
    capsys.readouterr()
    assert rosco(["deploy", "add", "my_rocker", "--behavior", "behaviors/rocker_switch.yaml", "--tag", "4",
                  "--offset", "0.13", "-0.1", "0", "-90", "-90", "0"]) == 0
    assert "tag 4 seen on the map at" in capsys.readouterr().out
    seen = DeploymentStore("default").get("my_rocker").tag_pose
    shipped = next(d for d in load_deployments_file(deployments_seed("default")) if d.tag_id == 4).tag_pose
    assert np.linalg.norm(np.subtract(seen.xyz, shipped.xyz)) < 0.02        # the shipped one is checked on the world
    assert math.degrees((seen.transform().rotation.inv() * shipped.transform().rotation).magnitude()) < 1.0
    assert rosco(["deploy", "adjust", "my_rocker", "--dz", "0.01"]) == 0
    assert "moved the task frame 1.0 cm up" in capsys.readouterr().out


def test_without_a_set_where_and_sim_place_say_what_to_start(capsys):
    for argv, message in ((["where"], "rosco where: error: no base answered on "),
                          (["sim", "place", "living_light"], "rosco sim: error: rosco sim place works only on the "
                                                             "simulator: no sim bridge answered within 3 s")):
        assert rosco(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith(message) and err.count("\n") == 1, err
        assert "`rosco launch default`" in err


@pytest.mark.parametrize("pose, message", [
    ("2.5,2", "pose '2.5,2': give x,y,yaw_deg (e.g. 2.5,2.0,90) or a pose of home 'default': bedroom_drawers"),
    ("2.5,2,nan", "pose '2.5,2,nan': x, y and yaw_deg must be finite numbers"),
    ("livng_light", "did you mean 'living_light'"),
    ("1.0,0.1,0", "(1, 0.1) is in an obstacle on home 'default''s map: the base needs 0.325 m all round"),
    ("4.9,1,0", "(4.9, 1) is only 0.05 m from an obstacle on home 'default''s map"),
    ("20,3,0", "(20, 3) is outside home 'default''s map"),
])
def test_a_bad_pose_is_refused_before_anything_moves(capsys, pose: str, message: str):
    assert rosco(["sim", "place", pose]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1, err
