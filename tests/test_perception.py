"""Perception in a launched set (sim_bridge, robot_state, perception), checked against the
evaluation-only true poses: tag poses at 1 m and 2 m, the last known pose of a tag out of view,
the face frame, a snapshot's point cloud on a wall, a live task frame following `rosco deploy
adjust`, garbage and absurd goals refused; and a clicked point reaching its waiter."""
from __future__ import annotations

import math
import os
import random
import subprocess
import sys
import threading
from dataclasses import dataclass
from typing import Iterator

import cv2
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from benchmarks.perception import Scene, detect_face, detect_tags, rotation_error_deg, snapshot, true_face_xyz
from lcmtypes import detect_tags_goal_t, tag_detections_t, watch_tags_t
from pr2_description import HEAD_CAMERA_FRAME
from rosco.actions import ActionClient, GoalStatus
from rosco.bus import Bus
from rosco.channels import DETECT_FACE, DETECT_TAGS, RGBD_SNAPSHOT, WATCH_TAGS_CHANNEL, subscribed_by
from rosco.cli import main as rosco
from rosco.clicks import CLICKED_POINT_CHANNEL, wait_for_click
from rosco.clock import Clock
from rosco.frames import Transform, TransformBuffer
from rosco.images import decode_cloud
from services.perception.service import TAGS_CHANNEL, Cameras
from tests.support import Processes, wait_for

WALL_TAG = 1                      # the living-room light's tag, on the wall x = 5 facing -x
OTHER_WALL_TAG = 4                # the living-room rocker's, on the same wall
SOUTH_WALL_Y = 0.05               # the living room's south wall surface (wall line y = 0, 0.1 m thick)
LOST_TIMEOUT_S = 5.0              # `make test` loads 2 cores past 10: a server may miss 0.7 s of heartbeats


@dataclass
class World:
    bus: Bus
    clock: Clock
    scene: Scene
    tags: ActionClient
    faces: ActionClient
    snapshots: ActionClient
    env: dict[str, str]          # what a CLI needs to reach this set and its deployments


@pytest.fixture(scope="module")
def world(tmp_path_factory: pytest.TempPathFactory) -> Iterator[World]:
    """One launched set for the module, on its own port and ROSCO_HOME, with the true poses.

    Launching takes seconds, so the tests share it; each drives the robot and points the head
    where it needs them, so none depends on another's leftovers.
    """
    url = f"udpm://239.255.76.67:{random.randrange(20000, 60000)}?ttl=0"
    env = {"LCM_DEFAULT_URL": url, "ROSCO_HOME": str(tmp_path_factory.mktemp("rosco_home"))}
    processes = Processes()
    try:
        # The detector's own accuracy: the camera exactly where its calibration says, without
        # noise (tests/test_camera_errors.py and `rosco bench perception` measure it with them).
        processes.python("-m", "sim_bridge", "--rtf", "2", "--camera-errors", "0", env=env)
        processes.python("-m", "services.robot_state", env=env)
        processes.python("-m", "services.perception", env=env)
        with Bus("perception-test", url) as bus:
            clock = Clock(bus)
            scene = Scene(bus, clock)
            assert scene.wait_ready(60), "no sim clock, true poses or odom on tf"
            clients = [ActionClient(bus, clock, spec, lost_timeout=LOST_TIMEOUT_S)
                       for spec in (DETECT_TAGS, DETECT_FACE, RGBD_SNAPSHOT)]
            assert all(c.wait_for_server(30) for c in clients), "perception's actions did not come up"
            yield World(bus, clock, scene, *clients, env)
            for client in clients:
                client.close()
            scene.close()
    finally:
        processes.stop_all()


def face_tag(world: World, tag_id: int, distance: float, off_normal_deg: float = 0.0) -> Transform:
    """Drives to a view of the tag with the head straight ahead; the tag's true pose."""
    assert world.scene.point_head(0.0, 0.0)
    truth = world.scene.tag(tag_id)
    pose = world.scene.view_pose(truth.translation, truth.rotation.apply([0.0, 0.0, 1.0]), distance, off_normal_deg)
    assert world.scene.drive_to(*pose), f"the robot did not reach {pose}"
    return truth


def test_a_capture_is_placed_on_the_map_by_the_pose_at_its_time_not_the_newest_before():
    """Regression: tags hung from odom, which drifts (a task frame 70 cm off after 40 min), and a
    capture took the newest odometry before it, up to 0.45 s old under load on a turning base."""
    with Bus("cameras-test") as bus:
        clock = Clock(bus, "wall")
        tf = TransformBuffer(bus, clock)
        cameras = Cameras(bus, clock, tf, ("map", "odom"))
        try:
            now = clock.now()
            tf.add("odom", "base_footprint", now - 0.4, Transform.identity())
            frame, pose = cameras.base_at(now - 0.4)
            assert frame == "odom" and np.allclose(pose.translation, 0.0)        # no localizer: odom
            for stamp in (now - 1.0, now):              # the localizer's correction, held still
                tf.add("map", "odom", stamp, Transform(np.array([0.0, 1.0, 0.0]), Rotation.identity()))
            moved = Transform(np.array([1.0, 0.0, 0.0]), Rotation.identity())
            lagging = threading.Timer(0.2, lambda: tf.add("odom", "base_footprint", now, moved))
            lagging.start()
            frame, pose = cameras.base_at(now - 0.2)
            lagging.join()
            assert frame == "map" and np.allclose(pose.translation, [0.5, 1.0, 0.0])
        finally:
            cameras.close()


@pytest.mark.parametrize("distance, max_mm, max_deg", [(1.0, 10.0, 2.0), (2.0, 20.0, 3.0)])
def test_tag_pose_matches_the_true_pose(world: World, distance: float, max_mm: float, max_deg: float):
    truth = face_tag(world, WALL_TAG, distance, off_normal_deg=-15.0)
    camera = world.scene.in_base(truth).translation - world.scene.lookup("base_footprint", HEAD_CAMERA_FRAME).translation
    assert abs(np.linalg.norm(camera) - distance) < 0.15, f"camera is {np.linalg.norm(camera):.2f} m from the tag"
    handle = detect_tags(world.tags, [WALL_TAG])
    assert handle.status is GoalStatus.SUCCEEDED, handle.text
    assert list(handle.result.missing) == []
    seen = world.scene.lookup("base_footprint", f"tag_{WALL_TAG}")
    true_in_base = world.scene.in_base(truth)
    error_mm = float(np.linalg.norm(seen.translation - true_in_base.translation)) * 1e3
    assert error_mm < max_mm and rotation_error_deg(seen, true_in_base) < max_deg, \
        (error_mm, rotation_error_deg(seen, true_in_base))
    # The detection says the same as the frame: pose in odom, the camera's pixels.
    detections = handle.result.detections
    tag = next(t for t in detections.tags if t.id == WALL_TAG)
    in_odom = world.scene.lookup("odom", f"tag_{WALL_TAG}")
    assert detections.header.frame_id == "odom" and tag.depth_refined
    assert np.linalg.norm(np.array(tag.pose.position) - in_odom.translation) < 1e-6    # nothing re-placed it since
    width = 1280 if detections.camera == "head_hires" else 640
    assert np.all((np.array(tag.corners) >= 0) & (np.array(tag.corners) < width))


def test_a_tag_keeps_its_last_known_pose_when_the_robot_turns_away(world: World):
    scene = world.scene
    truth = face_tag(world, OTHER_WALL_TAG, 2.0)
    assert detect_tags(world.tags, [OTHER_WALL_TAG]).status is GoalStatus.SUCCEEDED
    frame = f"tag_{OTHER_WALL_TAG}"
    seen_before = scene.lookup("odom", frame)
    looks: list[tag_detections_t] = []
    world.bus.subscribe(TAGS_CHANNEL, tag_detections_t, looks.append)

    assert scene.point_head(1.4, 0.0), "the head did not turn"          # look along the wall
    turned = world.clock.now()
    watch_tags(world, 30.0)                                              # live tags, please
    assert world.clock.wait_until(lambda: any(m.header.utime / 1e6 > turned for m in looks), 10), \
        "perception took no look while watched"
    watch_tags(world, 0.0)
    assert all(OTHER_WALL_TAG not in [t.id for t in m.tags] for m in looks if m.header.utime / 1e6 > turned)
    kept = scene.lookup("odom", frame)
    assert np.linalg.norm(kept.translation - seen_before.translation) < 0.001
    missing = detect_tags(world.tags, [OTHER_WALL_TAG], timeout_s=0.0)
    assert list(missing.result.missing) == [OTHER_WALL_TAG]              # out of view...
    assert world.clock.wait_until(lambda: scene.tf.frames()[frame][1] > turned + 1.0, 5), "no longer re-published"
    still = scene.lookup("odom", frame)                                  # ...yet kept, never stale
    assert np.allclose(still.translation, kept.translation, atol=1e-9) and rotation_error_deg(still, kept) < 1e-6
    assert scene.tf.frames()[frame][2], "tag frames are static edges"
    error_m = np.linalg.norm(scene.lookup("base_footprint", frame).translation - scene.in_base(truth).translation)
    assert error_m < 0.01

    x, y, yaw = scene.robot_xy_yaw()                                     # now the base turns away too
    assert scene.drive_to(x, y, yaw + math.pi / 2)
    turned = world.clock.now()
    assert world.clock.wait_until(lambda: scene.tf.frames()[frame][1] > turned, 5)
    assert np.allclose(scene.lookup("odom", frame).translation, kept.translation, atol=1e-9)


def watch_tags(world: World, seconds: float, requester: str = "test") -> None:
    msg = watch_tags_t()
    msg.header.utime, msg.requester, msg.duration_s = world.clock.now_utime(), requester, seconds
    world.bus.publish(WATCH_TAGS_CHANNEL, msg)


def test_perception_looks_only_when_asked(world: World):
    """Regression: a tag loop of its own asked for snapshots all the time, and the simulator spent
    45 % of its time rendering pictures nobody looked at. Now: looks for goals, and while a watch
    lasts at --tag-hz (1 Hz); none when the watch ends or runs out."""
    looks: list[float] = []
    world.bus.subscribe(TAGS_CHANNEL, tag_detections_t, lambda m: looks.append(m.header.utime / 1e6))
    clock = world.clock
    began = clock.now()
    assert not clock.wait_until(lambda: looks, 4.0), f"looked {len(looks)} times unasked"
    asked = clock.now()
    watch_tags(world, 4.0)
    watched = clock.now()
    assert clock.wait_until(lambda: len(looks) >= 3, 20.0), f"{len(looks)} looks while watched"
    assert clock.wait_until(lambda: clock.now() > watched + 6.0, 20.0)
    during = [t for t in looks if t > watched]
    assert 3 <= len(during) <= 6, during                       # 1 Hz for 4 s (one may be under way at the end)
    quiet = clock.now()
    assert not clock.wait_until(lambda: any(t > quiet for t in looks), 4.0), "kept looking after the watch ran out"
    # The first look may be stamped (its picture's time) before watch_tags returned, never before it was asked.
    assert all(t >= asked for t in looks) and began < asked
    # `rosco frames --watch-tags` watches while it listens, and ends its watch when done.
    before = clock.now()
    shown = subprocess.run([sys.executable, "-m", "rosco.cli", "frames", "--listen", "3", "--watch-tags"],
                           capture_output=True, text=True, timeout=60, env={**os.environ, **world.env})
    assert shown.returncode == 0 and "tag_" in shown.stdout, shown.stderr
    assert any(t > before for t in looks), "rosco frames --watch-tags: perception did not look"
    ended = clock.now()
    assert not clock.wait_until(lambda: any(t > ended + 1.5 for t in looks), 4.0), "the CLI's watch outlived it"


def test_the_face_frame_is_within_5_cm_of_the_face(world: World):
    scene = world.scene
    assert scene.point_head(0.0, 1.3)                                    # looking at the floor
    nobody = detect_face(world.faces, "nobody", timeout_s=0.5)
    assert nobody.status is GoalStatus.SUCCEEDED and not nobody.result.found
    assert "nobody" not in scene.tf.frames()
    face = true_face_xyz()
    assert scene.point_head(0.0, 0.0)
    assert scene.drive_to(*scene.view_pose(face, np.array([1.0, 0.0, 0.0]), 1.4, 10.0))
    handle = detect_face(world.faces, "person_face", timeout_s=5.0)
    assert handle.status is GoalStatus.SUCCEEDED and handle.result.found, handle.text
    seen = scene.lookup("base_footprint", "person_face")
    true_in_base = scene.robot().inverse().apply(face)
    assert np.linalg.norm(seen.translation - true_in_base) < 0.05, (seen.translation, true_in_base)
    # No orientation frame given: z toward the robot's camera (horizontally), y up.
    camera = scene.lookup("base_footprint", HEAD_CAMERA_FRAME).translation
    toward = (camera - seen.translation) * [1.0, 1.0, 0.0]
    assert seen.rotation.apply([0.0, 0.0, 1.0]) @ (toward / np.linalg.norm(toward)) > 0.999
    assert seen.rotation.apply([0.0, 1.0, 0.0])[2] > 0.999
    # Oriented like a given frame: the base's.
    oriented = detect_face(world.faces, "person_face_base", "base_footprint", timeout_s=5.0)
    assert oriented.status is GoalStatus.SUCCEEDED and oriented.result.found
    assert rotation_error_deg(scene.lookup("base_footprint", "person_face_base"),
                              scene.lookup("base_footprint", "base_footprint")) < 0.5


def test_a_snapshot_point_cloud_lies_on_the_wall_it_sees(world: World):
    scene = world.scene
    assert scene.point_head(0.0, 0.0)
    assert scene.drive_to(3.5, 1.3, -math.pi / 2)                         # facing the bare south wall
    handle = snapshot(world.snapshots, "base_footprint", stride=2, with_hires=True)
    assert handle.status is GoalStatus.SUCCEEDED, handle.text
    result = handle.result
    header, xyz, rgb = decode_cloud(bytes(result.cloud))
    assert header.frame_id == result.header.frame_id == "base_footprint" and len(xyz) == result.n_points
    assert result.cloud_size < 2_000_000 and rgb.shape == xyz.shape
    world_xyz = scene.robot().apply(xyz.astype(float))
    near_wall = ((world_xyz[:, 0] > 2.3) & (world_xyz[:, 0] < 4.6) & (world_xyz[:, 2] > 0.2)
                 & (np.abs(world_xyz[:, 1] - SOUTH_WALL_Y) < 0.05))
    assert near_wall.sum() > 2000
    assert np.max(np.abs(world_xyz[near_wall, 1] - SOUTH_WALL_Y)) < 0.005
    # The camera pose at capture is tf's, and the images decode at their sizes.
    camera = scene.lookup("base_footprint", HEAD_CAMERA_FRAME)
    assert np.linalg.norm(np.array(result.camera_pose.position) - camera.translation) < 0.002
    images = {name: cv2.imdecode(np.frombuffer(bytes(image.data), np.uint8), cv2.IMREAD_UNCHANGED)
              for name, image in (("rgb", result.rgb), ("depth", result.depth), ("hires", result.hires))}
    assert images["rgb"].shape == (480, 640, 3) and images["depth"].dtype == np.uint16
    assert result.has_hires and images["hires"].shape == (960, 1280, 3)
    rejected = snapshot(world.snapshots, "nowhere")
    assert rejected.status is GoalStatus.REJECTED and "nowhere" in rejected.text


def test_adjusting_a_deployment_by_2_cm_moves_its_live_task_frame_by_2_cm(world: World, monkeypatch):
    """The shipped deployment 'living_light' hangs from tag 1; `rosco deploy adjust` moves it."""
    face_tag(world, WALL_TAG, 2.0)
    assert detect_tags(world.tags, [WALL_TAG]).status is GoalStatus.SUCCEEDED
    scene = world.scene
    assert wait_for(lambda: scene.tf.can_transform("odom", "task_living_light"), 10), "no task frame on tf"
    before = scene.lookup("odom", "task_living_light")
    monkeypatch.setenv("ROSCO_HOME", world.env["ROSCO_HOME"])           # the launched set's store
    assert rosco(["deploy", "adjust", "living_light", "--dx", "-0.02"]) == 0     # back toward the robot

    def moved() -> float:
        return float(np.linalg.norm(scene.lookup("odom", "task_living_light").translation - before.translation))
    assert wait_for(lambda: moved() > 0.01, 10), "the task frame did not follow the store"
    shift = scene.lookup("odom", "task_living_light").translation - before.translation
    assert abs(np.linalg.norm(shift) - 0.02) < 2e-4               # 2 cm (the tag did not move meanwhile)...
    assert shift @ before.rotation.apply([1.0, 0.0, 0.0]) > 0.0198   # ...along the task frame's x (off the wall)


def test_garbage_and_absurd_goals_are_refused_and_perception_lives_on(world: World):
    rng = random.Random(5)
    for channel in subscribed_by("perception"):
        valid = channel.type().encode()
        for junk in (b"", bytes(rng.getrandbits(8) for _ in range(200)), valid[: len(valid) // 2], valid[:8] + b"\xff" * 16):
            world.bus.publish_raw(channel.name, junk)
    nan_goal = detect_tags_goal_t()
    nan_goal.ids, nan_goal.n, nan_goal.timeout_s = [1], 1, math.nan
    nan_wait = world.tags.call(nan_goal, timeout=30.0)
    bad_name = detect_face(world.faces, "my face")
    robot_link = detect_face(world.faces, "base_link")
    no_frame = detect_face(world.faces, "f", orientation="nowhere")
    assert [h.status for h in (nan_wait, bad_name, robot_link, no_frame)] == [GoalStatus.REJECTED] * 4, \
        [h.text for h in (nan_wait, bad_name, robot_link, no_frame)]
    assert "timeout_s" in nan_wait.text and "no spaces" in bad_name.text and "another process" in robot_link.text
    assert "unknown frame 'nowhere'" in no_frame.text
    assert snapshot(world.snapshots, stride=99).status is GoalStatus.REJECTED
    assert detect_tags(world.tags, [], timeout_s=0.0).status is GoalStatus.SUCCEEDED   # still serving


def test_a_clicked_point_reaches_a_waiting_create_origin(capsys):
    with Bus("click-test") as bus:
        clock = Clock(bus)
        assert wait_for_click(bus, clock, 0.2) is None                  # nobody clicked: None, no hang
        got = []
        waiter = threading.Thread(target=lambda: got.append(wait_for_click(bus, clock, 30.0)))
        waiter.start()
        assert wait_for(lambda: any(s.channel == CLICKED_POINT_CHANNEL for s in bus.subscriptions), 5)
        assert rosco(["click", "0.5", "-0.25", "1.0", "--frame", "odom"]) == 0   # its own bus, as a CLI's
        assert "clicked (0.500, -0.250, 1.000) in 'odom'" in capsys.readouterr().out
        waiter.join(30)
        assert got and got[0] is not None, "the waiter heard no click"
        assert got[0].frame == "odom" and np.allclose(got[0].xyz, [0.5, -0.25, 1.0])
    assert rosco(["click", "1", "two", "3"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Y (m): 'two' is not a number" in err
