"""The simulated head camera is off its calibration and noisy, as a real one is (issue 14's
"the simulated world is too perfect"): per-run errors drawn from the seed, at the documented
magnitudes, and they really move where the world lands in the images the robot gets."""
from __future__ import annotations

import math
from typing import Iterator

import cv2
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rosco.images import decode_depth, decode_rgb
from sim_bridge.bridge import SimBridge
from sim_bridge.camera import CameraErrors
from sim_bridge.mechanisms.aruco_tag import ArucoTag

LIVING_LIGHT_TAG = 1


def test_errors_are_drawn_per_seed_at_their_documented_magnitudes():
    assert CameraErrors.draw(5, 0.0) == CameraErrors()
    assert CameraErrors.draw(5) == CameraErrors.draw(5) != CameraErrors.draw(6)
    draws = [CameraErrors.draw(seed) for seed in range(300)]
    rotation = np.degrees([d.mount_rotation_rad for d in draws])
    translation = np.array([d.mount_translation_m for d in draws]) * 1e3
    focal = np.array([d.focal_scale for d in draws]) - 1.0
    assert np.allclose(rotation.std(axis=0), 0.3, rtol=0.2)          # degrees, per axis
    assert np.allclose(translation.std(axis=0), 3.0, rtol=0.2)       # mm
    assert math.isclose(focal.std(), 0.01, rel_tol=0.2)
    assert math.isclose(CameraErrors.draw(5, 2.0).rgb_noise, 2 * CameraErrors.RGB_NOISE)


@pytest.fixture(scope="module", params=[0.0, 1.0], ids=["exact", "with_errors"])
def sim(request) -> Iterator[SimBridge]:
    bridge = SimBridge(None, seed=11, start_pose="living_light", camera_errors=request.param)
    for _ in range(60):
        bridge.step()
    yield bridge
    bridge.close()


def tag_pixels_off(sim: SimBridge) -> float:
    """How far (px) the tag's centre is seen in the 1280x960 image from where the robot's own
    calibration (camera_info's K, the camera pose tf gives) says it should be."""
    shot = sim.snapshot("head_hires", with_depth=False)
    image = decode_rgb(bytes(shot.rgb.data))
    detector = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50))
    corners, ids, _ = detector.detectMarkers(cv2.cvtColor(image, cv2.COLOR_RGB2GRAY))
    assert ids is not None and LIVING_LIGHT_TAG in ids.ravel()
    seen = corners[list(ids.ravel()).index(LIVING_LIGHT_TAG)].reshape(4, 2).mean(axis=0)
    tag = next(m for m in sim.home.mechanisms.values() if isinstance(m, ArucoTag) and m.marker_id == LIVING_LIGHT_TAG)
    base = sim.base.true_pose()
    world_from_base = (np.array([base.x, base.y, 0.0]), Rotation.from_euler("z", base.yaw))
    in_base = world_from_base[1].inv().apply(np.array(tag.pose.xyz) - world_from_base[0])
    camera = shot.rgb.camera_pose
    in_camera = Rotation.from_quat(camera.orientation).inv().apply(in_base - np.array(camera.position))
    K = np.array(shot.rgb.info.K).reshape(3, 3)
    predicted = (K @ in_camera)[:2] / in_camera[2]
    return float(np.linalg.norm(seen - predicted))


def test_the_image_shows_the_world_where_the_calibration_says_only_without_errors(sim):
    off = tag_pixels_off(sim)
    if sim.camera_errors == CameraErrors():
        assert off < 1.5, off
    else:
        # seed 11's draw; ~0.5 deg of mount error is ~9 px at 1050 px focal length
        assert off > 3.0, off


def test_images_and_depth_are_noisy_only_with_errors(sim):
    first, second = (sim.snapshot("head_rgbd", with_depth=True) for _ in range(2))
    rgb = [decode_rgb(bytes(s.rgb.data)).astype(np.float32) for s in (first, second)]
    depth = [decode_depth(bytes(s.depth.data)) for s in (first, second)]
    rgb_spread = float(np.std(rgb[0] - rgb[1]))
    depth_changed = float(np.mean(depth[0] != depth[1]))
    if sim.camera_errors == CameraErrors():
        assert rgb_spread == 0.0 and depth_changed == 0.0
    else:
        assert 1.0 < rgb_spread < 6.0, rgb_spread      # 2 grey levels each, through JPEG
        assert depth_changed > 0.3, depth_changed      # ~1.5 mm·z² against 1 mm steps
