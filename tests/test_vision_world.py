"""What the head cameras see of the home: exact pinhole images and depth, lighting that the room
lights change, ArUco tags and a face that OpenCV finds, and a person who takes what is offered."""
from __future__ import annotations

import math
from typing import Iterator

import cv2
import numpy as np
import pybullet as p
import pytest
from scipy.spatial.transform import Rotation

from rosco import images
from sim_bridge import camera
from sim_bridge.camera import HEAD_HIRES, HEAD_RGBD, LightingVariation, lighting_at, render
from sim_bridge.mechanisms.aruco_tag import ArucoTag
from sim_bridge.mechanisms.person import TAKE_RADIUS_M, SeatedPerson
from sim_bridge.world.core import Home

DT = 1.0 / 240.0


@pytest.fixture
def client() -> Iterator[int]:
    c = p.connect(p.DIRECT)
    try:
        yield c
    finally:
        p.disconnect(c)


@pytest.fixture
def home(client: int) -> Home:
    p.setGravity(0, 0, -9.81, physicsClientId=client)
    return Home(client, "default")


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray = np.array([0.0, 0.0, 1.0])) -> np.ndarray:
    """The rotation (columns: optical x, y, z in the world) of a camera at `eye` looking at `target`."""
    z = (target - eye) / np.linalg.norm(target - eye)
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def quat_of(rot: np.ndarray) -> tuple[float, float, float, float]:
    return tuple(Rotation.from_matrix(rot).as_quat())


def rot_of(quat: tuple[float, ...]) -> np.ndarray:
    return np.array(p.getMatrixFromQuaternion(list(quat))).reshape(3, 3)


def project(model: camera.CameraModel, eye: np.ndarray, rot: np.ndarray, point: np.ndarray) -> np.ndarray:
    local = rot.T @ (point - eye)
    return (model.K @ local)[:2] / local[2]


# -- the pinhole model and depth -----------------------------------------------------------

def test_pixels_and_depth_follow_the_intrinsics_exactly(client: int) -> None:
    """Small spheres land where K projects them, and a wall's depth is its true distance."""
    wall_x = 3.0
    half = [0.005, 4.0, 4.0]
    wall = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=[0.9, 0.9, 0.9, 1], physicsClientId=client)
    p.createMultiBody(0, -1, wall, [wall_x + half[0], 0, 1.0], physicsClientId=client)
    colours = {"red": [1, 0, 0, 1], "green": [0, 1, 0, 1], "blue": [0, 0, 1, 1]}
    centres = {"red": np.array([2.0, 0.5, 1.4]), "green": np.array([2.2, -0.6, 0.8]), "blue": np.array([1.8, 0.1, 0.6])}
    for name, centre in centres.items():
        ball = p.createVisualShape(p.GEOM_SPHERE, radius=0.015, rgbaColor=colours[name], physicsClientId=client)
        p.createMultiBody(0, -1, ball, centre.tolist(), physicsClientId=client)
    eye = np.array([0.2, 0.1, 1.1])
    rot = look_at(eye, np.array([3.0, -0.3, 0.9]), up=np.array([0.1, 0.05, 1.0]))
    lighting = camera.LIGHTS_ON
    for model in (HEAD_RGBD, HEAD_HIRES):
        image = render(client, model, eye, quat_of(rot), lighting, with_depth=True)
        assert image.rgb.shape == (model.height, model.width, 3) and image.rgb.dtype == np.uint8
        assert image.depth_m.shape == (model.height, model.width) and image.depth_m.dtype == np.float32
        rgb = image.rgb.astype(int)
        for name, centre in centres.items():
            channel = list(colours[name]).index(1)
            others = [i for i in range(3) if i != channel]
            mask = (rgb[:, :, channel] > 60) & (rgb[:, :, others].max(axis=2) < 20)
            rows, cols = np.nonzero(mask)
            assert len(rows) > 10, f"{name} sphere not seen by {model.name}"
            found = np.array([cols.mean(), rows.mean()])
            expected = project(model, eye, rot, centre)
            assert np.linalg.norm(found - expected) < 0.3, (model.name, name, found, expected)
        # Depth along the optical axis of wall pixels, vs the ray's intersection with the wall.
        for u, v in [(40, 30), (model.width // 2, model.height // 2), (model.width - 25, model.height - 40)]:
            ray = rot @ np.linalg.solve(model.K, np.array([u, v, 1.0]))   # optical z = 1
            true_z = (wall_x - eye[0]) / ray[0]
            assert abs(float(image.depth_m[v, u]) - true_z) < 0.01, (model.name, u, v)


def test_depth_png_round_trip_is_exact_to_a_millimetre() -> None:
    rng = np.random.default_rng(3)
    depth = rng.uniform(0.3, 12.0, (480, 640)).astype(np.float32)
    depth[:20] = 0.0              # no reading
    depth[20, :5] = np.nan        # also no reading
    back = images.decode_depth(images.encode_depth(depth))
    assert back.dtype == np.float32 and back.shape == depth.shape
    assert np.all(back[:21, :5] == 0.0)
    valid = np.isfinite(depth)
    assert np.max(np.abs(back[valid] - depth[valid])) <= 0.0005 + 1e-6
    rgb = (rng.uniform(0, 255, (48, 64, 3))).astype(np.uint8)
    assert images.decode_rgb(images.encode_rgb(rgb)).shape == rgb.shape


def test_camera_info_is_the_model_calibration() -> None:
    info = camera.camera_info(HEAD_RGBD)
    assert (info.width, info.height, info.distortion_model) == (640, 480, "plumb_bob")
    assert list(info.K) == [525.0, 0.0, 319.5, 0.0, 525.0, 239.5, 0.0, 0.0, 1.0]
    assert list(info.D) == [0.0] * 5
    assert list(info.P[:3]) == [525.0, 0.0, 319.5] and info.P[10] == 1.0
    hires = camera.camera_info(HEAD_HIRES)
    assert (hires.width, hires.K[0], hires.K[2], hires.K[5]) == (1280, 1050.0, 639.5, 479.5)
    assert list(info.decode(info.encode()).K) == list(info.K)


# -- tags ----------------------------------------------------------------------------------

def test_every_tag_is_detected_with_its_true_pose_from_1m(home: Home) -> None:
    tags = [m for m in home.mechanisms.values() if isinstance(m, ArucoTag)]
    assert tags, "the default home has no aruco_tag"
    info = camera.camera_info(HEAD_RGBD)
    K = np.array(info.K).reshape(3, 3)
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    for tag in tags:
        truth = tag.state()
        tag_xyz, tag_rot = np.array(truth["xyz"]), rot_of(truth["quat"])
        detector = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, tag.dictionary)),
                                           params)
        # 1 m straight in front, looking back at the tag, marker upright in the image.
        eye = tag_xyz + tag_rot[:, 2] * 1.0
        cam_rot = tag_rot @ np.diag([1.0, -1.0, -1.0])
        image = render(home.client, HEAD_RGBD, eye, quat_of(cam_rot), lighting_at(home, eye), with_depth=False)
        corners, ids, _ = detector.detectMarkers(cv2.cvtColor(image.rgb, cv2.COLOR_RGB2GRAY))
        ids = [] if ids is None else ids.ravel().tolist()
        assert truth["id"] in ids, f"{tag.name}: tag {truth['id']} not detected (saw {ids})"
        found = corners[ids.index(truth["id"])].reshape(4, 2).astype(np.float64)
        h = tag.size_m / 2
        square = np.array([[-h, h, 0], [h, h, 0], [h, -h, 0], [-h, -h, 0]], dtype=np.float64)
        # IPPE's two solutions nearly coincide this close to fronto-parallel: keep the one that
        # reprojects best (solvePnP alone sometimes returns a wrong rotation here).
        _, rvecs, tvecs, errors = cv2.solvePnPGeneric(square, found, K, np.zeros(5), flags=cv2.SOLVEPNP_IPPE_SQUARE)
        best = int(np.argmin(np.ravel(errors)))
        rot_cm, _ = cv2.Rodrigues(rvecs[best])
        xyz = cam_rot @ tvecs[best].ravel() + eye
        rot = cam_rot @ rot_cm
        angle = math.degrees(math.acos(np.clip((np.trace(rot.T @ tag_rot) - 1) / 2, -1, 1)))
        error_m = float(np.linalg.norm(xyz - tag_xyz))
        assert error_m < 0.01, f"{tag.name}: position off by {error_m:.4f} m"
        assert angle < 2.0, f"{tag.name}: orientation off by {angle:.2f} deg"


# -- the person ----------------------------------------------------------------------------

def person_of(home: Home) -> SeatedPerson:
    people = [m for m in home.mechanisms.values() if isinstance(m, SeatedPerson)]
    assert people, "the default home has no seated_person"
    return people[0]


def face_view(person: SeatedPerson) -> tuple[np.ndarray, np.ndarray]:
    """A head camera 1.5 m in front of the face at 1.3 m height, looking at the face."""
    face = np.array(person.face_pose.xyz)
    out = rot_of(person.face_pose.quat)[:, 2]
    eye = face + out * 1.5
    eye[2] = 1.3
    return eye, look_at(eye, face)


def test_the_face_detector_finds_the_face_from_1_5m(home: Home) -> None:
    person = person_of(home)
    eye, rot = face_view(person)
    image = render(home.client, HEAD_RGBD, eye, quat_of(rot), lighting_at(home, eye), with_depth=False)
    cascade = cv2.CascadeClassifier(cv2.data.haarcascades + "haarcascade_frontalface_default.xml")
    faces = cascade.detectMultiScale(cv2.cvtColor(image.rgb, cv2.COLOR_RGB2GRAY), 1.1, 5)
    u, v = project(HEAD_RGBD, eye, rot, np.array(person.face_pose.xyz))
    assert any(x <= u <= x + w and y <= v <= y + h for x, y, w, h in faces), (faces, (u, v))


def test_turning_the_room_light_off_darkens_the_image(home: Home) -> None:
    person = person_of(home)
    eye, rot = face_view(person)
    room = home.room_at(eye[0], eye[1])
    assert room is not None and room.light_on

    def mean_intensity() -> float:
        image = render(home.client, HEAD_RGBD, eye, quat_of(rot), lighting_at(home, eye), with_depth=False)
        return float(cv2.cvtColor(image.rgb, cv2.COLOR_RGB2GRAY).mean())

    lit = mean_intensity()
    room.light_on = False
    home.update(DT)
    dark = mean_intensity()
    assert dark < 0.7 * lit, (lit, dark)
    # Per-run variation: reproducible from its seed, different between seeds, still "lights on".
    room.light_on = True
    varied = [LightingVariation.draw(seed) for seed in (1, 2)]
    assert varied[0] == LightingVariation.draw(1) and varied[0] != varied[1]
    lightings = [lighting_at(home, eye, v) for v in varied]
    assert lightings[0] != lightings[1] and lightings[0] != lighting_at(home, eye)
    for lighting in lightings:
        image = render(home.client, HEAD_RGBD, eye, quat_of(rot), lighting, with_depth=False)
        assert abs(float(cv2.cvtColor(image.rgb, cv2.COLOR_RGB2GRAY).mean()) - lit) < 0.2 * lit


def test_the_person_takes_an_object_held_at_their_hand(home: Home) -> None:
    c = home.client
    person = person_of(home)
    hand = np.array(person.state()["hand_xyz"])
    assert 0.7 <= hand[2] <= 0.9
    half = [0.03, 0.03, 0.06]
    shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
    visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=[0.1, 0.6, 0.9, 1], physicsClientId=c)
    start = hand + np.array([0.0, 0.0, 0.02])
    cup = p.createMultiBody(0.2, shape, visual, start.tolist(), physicsClientId=c)
    home.graspable[cup] = "test_cup"
    # A stand-in for the robot's gripper: holds the cup where it is, up to 80 N.
    gripper = p.createConstraint(cup, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], start.tolist(),
                                 physicsClientId=c)
    p.changeConstraint(gripper, maxForce=80.0, physicsClientId=c)
    toward_person = -rot_of(person.pose.quat)[:, 0]
    tug_n = 0.0
    for _ in range(int(1.5 / DT)):
        p.stepSimulation(physicsClientId=c)
        home.update(DT)
        force = np.array(p.getConstraintState(gripper, physicsClientId=c)[:3])
        tug_n = max(tug_n, float(-force @ toward_person))   # what the gripper resists
    assert person.state()["holding"] == "test_cup"
    assert tug_n > 15.0, f"no tug felt at the gripper ({tug_n:.1f} N)"
    # The gripper lets go: the person keeps the cup and draws it back to their lap.
    p.removeConstraint(gripper, physicsClientId=c)
    for _ in range(int(2.5 / DT)):      # settle 0.5 s, draw back 0.6 s, down to the lap 1 s
        p.stepSimulation(physicsClientId=c)
        home.update(DT)
    xyz = np.array(p.getBasePositionAndOrientation(cup, physicsClientId=c)[0])
    state = person.state()
    assert state["holding"] == "test_cup"
    assert xyz[2] > 0.6, f"the cup fell ({xyz})"
    assert np.linalg.norm(xyz - np.array(state["hand_xyz"])) < TAKE_RADIUS_M
    assert (xyz - start) @ toward_person > 0.15, "the cup was not drawn toward the person"
    assert state["hand_xyz"][2] < hand[2] - 0.04, "the hand did not come down to the lap"
