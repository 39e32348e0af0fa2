"""The site files of a home (site.yaml, map.yaml) are checked as user input: every problem with its line."""
from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest

import homes
from homes.occupancy import MapFile, OccupancyMap
from rosco.errors import UserError

REPO = Path(__file__).resolve().parents[1]


def test_the_default_site_names_every_deployment_pose():
    site = homes.site("default")
    assert site.start_pose(None, "x") == (2.5, 2.0, 0.0)
    x, y, yaw = site.start_pose("bedroom_drawers", "x")
    assert (x, y) == (2.5, 6.2) and yaw == pytest.approx(math.pi / 2)
    assert site.robot_start.poses["person"].head_deg == [-31.0, 26.0]
    assert set(site.robot_start.regions) == {"living_room", "kitchen", "bedroom"}


def test_every_problem_of_a_site_file_is_named_with_its_line(tmp_path: Path):
    path = tmp_path / "site.yaml"
    path.write_text("format: 1\nname: flat\nrobot_start:\n  poses:\n"
                    "    short: {xyz: [1, 2]}\n"
                    "    nan: {xyz: [1, 2, .nan]}\n"
                    "    typo: {xyz: [1, 2, 0], hed_deg: [0, 10]}\n"
                    "  regions: {kitchen: [0, 0, 1]}\n")
    with pytest.raises(UserError) as refused:
        homes.load_site(path)
    assert str(refused.value).splitlines() == [
        f"{path}:5: field 'robot_start.poses.short.xyz': must have at least 3 items, got 2; "
        "set it to the position [x, y, z] in metres on the map",
        f"{path}:6: field 'robot_start.poses.nan.xyz[3]': must be a finite number (not .nan or .inf), got .nan",
        f"{path}:7: field 'robot_start.poses.typo.hed_deg': unknown field; did you mean 'head_deg'?",
        f"{path}:8: field 'robot_start.regions.kitchen': must have at least 4 items, got 3",
    ]


def test_items_are_counted_from_one(tmp_path: Path):
    """The first item of a list is [1] in a site file and in a deployments file: no message counts from 0."""
    from homes.deployments import DeploymentError, load_deployments_file

    site = tmp_path / "site.yaml"
    site.write_text("format: 1\nname: flat\nrobot_start:\n  poses:\n    door: {xyz: [.nan, 2, 0]}\n")
    with pytest.raises(UserError) as refused:
        homes.load_site(site)
    assert str(refused.value) == (f"{site}:5: field 'robot_start.poses.door.xyz[1]': must be a finite number "
                                  "(not .nan or .inf), got .nan")
    deployments = tmp_path / "deployments.yaml"
    deployments.write_text("format: 1\ndeployments:\n  - {name: lamp, behavior: b.yaml, tag: one}\n")
    with pytest.raises(DeploymentError) as refused:
        load_deployments_file(deployments)
    assert str(refused.value).startswith(f"{deployments}:3: deployments[1]: field 'tag': ")


def test_a_duplicate_pose_name_is_refused_not_overwritten(tmp_path: Path):
    path = tmp_path / "site.yaml"
    path.write_text("format: 1\nname: flat\nrobot_start:\n  poses:\n"
                    "    door: {xyz: [1, 2, 0]}\n    door: {xyz: [3, 4, 0]}\n")
    with pytest.raises(UserError, match=rf"{path}:6: key 'door' appears twice .*lines 5 and 6"):
        homes.load_site(path)


def test_an_unknown_home_lists_the_known_ones():
    with pytest.raises(UserError, match="no home named 'nowhere'; known homes: default"):
        homes.home_folder("nowhere")
    with pytest.raises(UserError, match="no home named '../default'"):
        homes.home_folder("../default")


def test_a_start_pose_that_is_not_a_pose_says_what_to_give():
    with pytest.raises(UserError, match="give x,y,yaw_deg .* or a pose of home 'default': bedroom_drawers"):
        homes.site("default").start_pose("kitchn", "ROSCO_START_POSE='kitchn'")
    with pytest.raises(UserError, match="finite"):
        homes.site("default").start_pose("1,nan,0", "--start-pose")


def test_the_shipped_map_loads_and_a_bad_one_names_its_fields(tmp_path: Path):
    grid = OccupancyMap.load(homes.map_file("default"))
    assert grid.resolution == 0.05 and grid.laser.any() and grid.start_pose == (2.5, 2.0, 0.0)
    path = tmp_path / "map.yaml"
    path.write_text("image: map.png\nresolution: -0.05\norigin: [0, 0]\nnegate: 2\nfree_tresh: 0.1\n")
    with pytest.raises(UserError) as refused:
        OccupancyMap.load(path)
    lines = str(refused.value).splitlines()
    assert lines[0] == f"{path}:2: field 'resolution': must be a number > 0, got -0.05; set it to the cell size in metres"
    assert lines[1].startswith(f"{path}:3: field 'origin': must have at least 3 items, got 2")
    assert lines[2].startswith(f"{path}:4: field 'negate':")
    assert lines[3] == f"{path}:5: field 'free_tresh': unknown field; did you mean 'free_thresh'?"


def test_a_saved_map_reads_back_the_same(tmp_path: Path):
    grid = OccupancyMap.load(homes.map_file("default"))
    out = tmp_path / "copy.yaml"
    grid.save(out, comment="a copy")
    again = OccupancyMap.load(out)
    assert (again.laser == grid.laser).all() and (again.obstacle == grid.obstacle).all()
    assert (again.known == grid.known).all() and again.start_pose == grid.start_pose
    assert sorted(p.name for p in tmp_path.iterdir()) == ["copy.png", "copy.yaml"]   # no temporary left
    assert MapFile.model_json_schema()["required"] == ["image", "resolution", "origin"]


def test_the_base_refuses_a_bad_map_in_one_line(tmp_path: Path):
    path = tmp_path / "map.yaml"
    path.write_text("image: map.png\nresolution: 0.05\norigin: [0, 0, .inf]\n")
    done = subprocess.run([sys.executable, "-m", "services.base", "--map", str(path)], capture_output=True,
                          text=True, timeout=60, cwd=REPO)
    assert done.returncode == 2, done.stderr
    assert done.stderr.strip() == (f"base: error: {path}:3: field 'origin[3]': must be a finite number "
                                   f"(not .nan or .inf), got .inf")


def test_a_deployment_name_used_twice_is_refused_on_its_second_line(tmp_path: Path):
    from homes.deployments import DeploymentError, load_deployments_file

    path = tmp_path / "deployments.yaml"
    path.write_text("format: 1\ndeployments:\n  - {name: lamp, behavior: b.yaml, tag: 1}\n"
                    "  - {name: door, behavior: b.yaml, tag: 2}\n  - {name: lamp, behavior: c.yaml, tag: 3}\n")
    with pytest.raises(DeploymentError) as refused:
        load_deployments_file(path)
    assert str(refused.value) == (f"{path}:5: deployments[3]: field 'name': the name 'lamp' is used twice in "
                                  f"the file; give each deployment its own")
